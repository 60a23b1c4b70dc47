model: &a {obs: *a}
