name: x
controllers: [{controller: afc, mass: ilc-trial}]
