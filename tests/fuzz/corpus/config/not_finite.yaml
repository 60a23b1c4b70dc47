data: {return_scale: .inf, valid_fraction: .nan, datasets: [{path: a}]}
