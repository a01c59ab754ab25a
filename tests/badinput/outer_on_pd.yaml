name: x
controllers: [{controller: pd, outer: pid}]
