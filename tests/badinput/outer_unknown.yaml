name: x
controllers: [{controller: afc, outer: lqr}]
