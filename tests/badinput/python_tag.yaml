name: bad
model: {t_end: 0.5}
base: !!python/object/apply:os.system ["echo pwned"]
controllers: [pd]
