name: bad
controller: pd
tune: {kp: {init: 0.3}}
batch: {axes: {vehicle.payload: {linspace: [0, 500, 4097]}}}
