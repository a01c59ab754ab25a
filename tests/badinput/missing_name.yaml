model: {t_end: 0.5}
controllers: [pd]
