link: {model: cone}
