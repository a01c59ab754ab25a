name: x
model: {road: bump_hole, road_lines: 32}
controllers: [passive]
