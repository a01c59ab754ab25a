name: x
trials: 5
controllers: [pd]
