# Section X: handoff attempts and successes over all the trials of Tables I-III.
name: handoffs
kind: aggregate
title: "Section X: handoffs over Tables I-III"
paper: handoffs
of: [table1, table2, table3]
