name: x
controllers: [{controller: afc, loop: sampled}]
base:
  afc: {delay: 2}
