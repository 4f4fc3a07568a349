# Free parameters fitted on Table I (the square, 1 + 1) only, then used unchanged for
# Tables II and III. How they were fitted and how far the predictions land: README.md.
fitted_on: table1
set: {}
