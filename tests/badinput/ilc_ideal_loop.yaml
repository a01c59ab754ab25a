name: x
trials: 5
controllers: [{controller: afc, loop: ideal}]
