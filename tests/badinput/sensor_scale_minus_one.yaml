name: x
controllers: [afc]
base:
  sensors: {accel_scale: -1}
