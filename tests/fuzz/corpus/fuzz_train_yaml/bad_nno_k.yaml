{algo: nno, nno_k: 65}
