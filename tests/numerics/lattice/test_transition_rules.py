"""Edge cases of the lattice transition rules (eq. (10)) that the statistical tests cannot see:
a site recovers when its accumulated strain *reaches* the recovery bound and yields when
``|sigma|`` *reaches* its threshold (both ``>=``), checked on a hand-built state through the
compiled (or plain-Python) kernel that the numba backend runs."""
import numpy as np

from alys.numerics.lattice import kernels as K

INF = np.inf


def _state(sig, nmask, sc_eff, rec_thr, acc):
    N = len(sig)
    S = np.zeros((K.ROWS, N))
    S[K.SIG], S[K.NMASK], S[K.SC_EFF] = sig, nmask, sc_eff
    S[K.SC_NEXT], S[K.REC_THR], S[K.ACC] = 2.0, rec_thr, acc
    return S


def _step(S, rec=0.5, scale=0.1):
    N = S.shape[1]
    yields, ycount = np.zeros(N, np.int64), np.zeros(1, np.int64)
    nplastic = np.array([int((S[K.NMASK] > 0).sum())], np.int64)
    k = K.transitions(S, np.ones(1, bool), np.array([rec]), scale, N, yields, ycount, nplastic, None)
    return k, yields[:k], nplastic[0]


def test_plastic_site_recovers_when_its_strain_reaches_the_bound_exactly():
    # sites 0, 1 plastic with acc == bound and acc just below it; sites 2, 3 elastic below threshold
    S = _state(sig=[0.3, 0.3, 0.1, -0.1], nmask=[0.1, 0.1, 0.0, 0.0], sc_eff=[INF, INF, 1.0, 1.0],
               rec_thr=[0.5, 0.5, INF, INF], acc=[0.5, np.nextafter(0.5, 0.0), 0.0, 0.0])
    k, _, nplastic = _step(S)
    assert k == 0
    assert S[K.NMASK].tolist() == [0.0, 0.1, 0.0, 0.0]
    assert S[K.REC_THR, 0] == INF and S[K.SC_EFF, 0] == 2.0      # the drawn next threshold
    assert nplastic == 1
    np.testing.assert_array_equal(S[K.TMP], S[K.SIG] * S[K.NMASK])


def test_elastic_site_yields_when_stress_reaches_the_threshold_exactly():
    S = _state(sig=[1.0, -1.0, np.nextafter(1.0, 0.0), 0.0], nmask=[0.0] * 4, sc_eff=[1.0] * 4,
               rec_thr=[INF] * 4, acc=[0.7] * 4)
    k, flat, nplastic = _step(S, rec=0.25)
    assert k == 2 and flat.tolist() == [0, 1] and nplastic == 2
    assert S[K.NMASK].tolist() == [0.1, 0.1, 0.0, 0.0]
    assert S[K.REC_THR].tolist() == [0.25, 0.25, INF, INF] and S[K.ACC].tolist() == [0.0, 0.0, 0.7, 0.7]
