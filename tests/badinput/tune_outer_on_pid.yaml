name: bad
controller: pid
outer: lqi
tune: {kp: {init: 0.3}}
