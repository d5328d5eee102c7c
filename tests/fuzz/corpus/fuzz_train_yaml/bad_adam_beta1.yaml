adam_beta1: 1.0
