# NNO with a presence flag per slot.
algo: nno
nno_k: 5
nno_presence: true
