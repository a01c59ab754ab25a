name: x
trials: 5
controllers: [{controller: afc, mass: ilc}]
