name: bad
controller: afc
loop: ideal
base: {actuator: {tau: 0.01}}
tune: {kp: {init: 0.3}}
