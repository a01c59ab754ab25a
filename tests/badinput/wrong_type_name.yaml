name: [bad]
controllers: [pd]
axes: {vehicle.payload: [0, 100]}
