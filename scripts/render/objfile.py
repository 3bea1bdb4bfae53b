"""OBJ reading for the render scripts: positions and triangles (n-gons split as fans)."""
import numpy as np


def read_obj(path):
    vs, fs = [], []
    for line in open(path):
        t = line.split()
        if t and t[0] == "v":
            vs.append([float(x) for x in t[1:4]])
        elif t and t[0] == "f":
            idx = [int(x.split("/")[0]) - 1 for x in t[1:]]
            fs += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(vs), np.array(fs)
