train: 5
data: {datasets: [{path: a}]}
