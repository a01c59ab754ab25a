name: x
model: {road: iso8608, ride: "yes"}
controllers: [passive]
