name: [bad
controllers: [pd]
