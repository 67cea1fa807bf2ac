a: 1
unknown_key: 2
