"""The log-linear factor of the DCG: p(phi = 1 | gamma, lambda, children) =
sigmoid(l^T W g), trained by L2-regularised L-BFGS (scipy).

One model scores a whole space at once: the static part as a sparse
matrix-vector product, the child part from the (symbol, column) entries the
Space computes. Training groups phrases by space (one space for annotations,
one per map for behaviours) so each group is scored as dense matrices.
"""
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.sparse as sp
from tqdm import tqdm

from .features import ChildColumns, FeatureIndex, Space, child_columns


@dataclass
class Row:
    language: list          # language feature names of the phrase
    children: frozenset     # the children's groundings
    gold: frozenset         # the phrase's groundings
    named: frozenset = frozenset()   # what the phrase's own words name (features.phrase_meaning)


class FactorModel:
    def __init__(self, lindex: FeatureIndex, gindex: FeatureIndex, W: np.ndarray | None = None):
        self.lindex, self.gindex = lindex, gindex
        self.W = W
        self._padded = None

    def lang_vector(self, names) -> np.ndarray:
        ix = self.lindex.ix
        return np.array(sorted({ix[n] for n in names if n in ix}), dtype=np.int64)

    def columns(self, space: Space) -> ChildColumns:
        """child_columns, kept with the space's shared caches: the spaces of
        one map's objects share them however often its geometry changes."""
        cache = space.shared.setdefault("columns", {})
        if self not in cache:
            cache[self] = child_columns(space, self.gindex)
        return cache[self]

    def scorer(self, lang_ix, space: Space, subset=None, named=frozenset()):
        """children's groundings -> scores of every symbol of space, or only
        of the indexes in subset (HDCG: the other symbols are not evaluated
        at all). The static part is the same for every set of children a
        phrase's beam offers, so it is computed once, here."""
        if self._padded is None:      # W with the "no feature" column of feature tables, zero
            self._padded = np.hstack([self.W, np.zeros((len(self.W), 1))])
        # np.add.reduce is what .sum calls, without its Python wrapper
        a = np.add.reduce(self._padded[lang_ix], axis=0)                 # (nG + 1,)
        feat = space.feature_table(len(self.gindex))
        static = np.add.reduce(a[feat if subset is None else feat[subset]], axis=1)
        columns = self.columns(space)

        def logits(children) -> np.ndarray:
            s = static.copy()
            pos, cols = space.child_entries(children, columns, subset, named)
            if len(pos):
                np.add.at(s, pos, a[cols])
            return s
        return logits

    # ------------------------------------------------------------ training
    @classmethod
    def train(cls, groups, gindex: FeatureIndex, l2: float = 0.05, max_iter: int = 200,
              progress: str | None = None) -> "FactorModel":
        """groups: [(space, [Row, ...]), ...], spaces built with gindex.
        Deterministic: no randomness, features indexed in first-seen order."""
        lindex = FeatureIndex()
        for space, rows in groups:
            for r in rows:
                for n in r.language:
                    lindex.get(n)
        prepared = []
        # child feature columns first, so gindex has them before freezing
        for space, rows in groups:
            cols = child_columns(space, gindex)
            # identical phrases ("the hall" -> hallway) are one weighted row
            counts = {}
            for r in rows:
                key = (tuple(sorted(set(r.language))), r.children, r.gold, r.named)
                counts[key] = counts.get(key, 0) + 1
            rows = [Row(list(k[0]), *k[1:]) for k in counts]
            prepared.append((space, rows, cols, np.array(list(counts.values()), dtype=np.float32)))
        nL, nG = len(lindex), len(gindex)
        lindex.frozen = gindex.frozen = True
        data = []
        for space, rows, cols, weight in prepared:
            L = sp.csr_matrix((np.ones(sum(len(set(r.language)) for r in rows)),
                               (np.repeat(np.arange(len(rows)), [len(set(r.language)) for r in rows]),
                                [lindex.ix[n] for r in rows for n in sorted(set(r.language), key=lindex.ix.get)])),
                              shape=(len(rows), nL))
            G = space.static_matrix(nG).tocsr().astype(np.float32)
            ci, cs, cc = [], [], []
            Y = np.zeros((len(rows), len(space)), dtype=bool)
            for i, r in enumerate(rows):
                srow, scol = space.child_entries(r.children, cols, named=r.named)
                ci.append(np.full(len(srow), i))
                cs.append(srow)
                cc.append(scol)
                for g in r.gold:
                    j = space.index.get(g)
                    if j is not None:
                        Y[i, j] = True
            data.append((L, G, np.concatenate(ci), np.concatenate(cs), np.concatenate(cc), Y, weight[:, None]))
        bar = tqdm(total=max_iter, desc=progress, leave=False, disable=progress is None)

        def loss_grad(w):
            W = w.reshape(nL, nG)
            total, grad = 0.5 * l2 * float(w @ w), l2 * W.copy()
            for L, G, ci, cs, cc, Y, wt in data:
                P, M = Y.shape
                # float32 for the (phrases x symbols) arrays: half the memory
                # traffic; sums over them are still taken in float64
                A = np.asarray(L @ W).astype(np.float32)       # (P, nG)
                Sc = np.ascontiguousarray((G @ A.T).T)         # (P, M) float32
                # child features: S[i, j] += A[i, col]; bincount sums repeated (i, j)
                Sc += np.bincount(ci * M + cs, weights=A[ci, cc], minlength=P * M).reshape(P, M)
                # softplus and sigmoid from one exp: e = exp(-|s|)
                e = np.exp(-np.abs(Sc))
                softplus = np.maximum(Sc, 0) + np.log1p(e)
                total += float((softplus * wt).sum(dtype=np.float64) - (Sc * wt)[Y].sum(dtype=np.float64))
                D = np.where(Sc >= 0, 1.0, e) / (1.0 + e)
                D[Y] -= 1.0
                D *= wt
                dA = np.asarray((G.T @ D.T).T, dtype=np.float64)   # (P, nG)
                dA += np.bincount(ci * nG + cc, weights=D[ci, cs], minlength=P * nG).reshape(P, nG)
                grad += np.asarray(L.T @ dA)
            bar.update(1)
            return total, grad.ravel()

        res = scipy.optimize.minimize(loss_grad, np.zeros(nL * nG), jac=True, method="L-BFGS-B",
                                      options={"maxiter": max_iter})
        bar.close()
        return cls(lindex, gindex, res.x.reshape(nL, nG))
