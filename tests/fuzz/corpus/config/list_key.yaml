model: {[a]: 1}
