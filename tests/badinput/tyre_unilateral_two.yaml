name: x
model: {road: iso8608}
controllers: [passive]
base: {tyre: {unilateral: 2}}
