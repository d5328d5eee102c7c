# The presence flag belongs to NNO slots: refused for DREAM.
algo: dream
nno_presence: true
