name: x
controllers: [lqi]
base:
  gains: {q5: 0}
