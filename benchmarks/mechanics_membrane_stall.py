"""Why the membrane candidate's whole stroke stops near 2.8 mm (stroke8b, docs/mechanics.md, eighth round).

    python benchmarks/mechanics_membrane_stall.py --save /tmp/jump.pkl            # the stroke (~2 min CPU)
    python benchmarks/mechanics_membrane_stall.py /tmp/jump.pkl [default|nokrylov] [ITERATIONS]

The first runs ``compression(table2, stroke_mm=70, the "membrane" preset)`` and pickles the arguments
of the first jump whose descent fails (``contact._jump``), printing the membranes' shortest pair (over
its rest) at every state; the second replays that jump's first descent
with a copy of ``contact.minimize`` that logs each iteration (energy, residual, branch, step, line
search), GMRES on or off, up to ITERATIONS (400, the solver's), and reports the residual by element
family, the triangles' floor, the fold limits, the stops, the membranes' shortest pairs and the
residual's rounding floor (``floor_N``) at the start and at the end. A one-off diagnosis: it copies
``minimize`` (keep it in step with contact.py if reused).
"""

import os
import pickle, sys, time
import numpy as np, scipy.sparse as sp
from yoshifab.mechanics import contact, newton
from yoshifab.mechanics.contact import _total, energy, flattest_hinge, PLAIN_MU
from yoshifab.mechanics.newton import krylov_solve, floor_N, extent_mm, softest_mode
from yoshifab.mechanics.elements import dihedral_derivatives, _stop_terms, _web_terms, stop_folds
from yoshifab.mechanics.floor import _fold_terms, _pressed_terms


def descent(space, u, max_iterations=400, max_move_mm=1.0, use_krylov=True, log=None):
    u = u.copy(); extent = extent_mm(model); e = energy(model, u, stack, floor)
    mu_last, decaying = 1e-5, True; last_plain = None; why = "max_iterations"
    for it in range(max_iterations + 1):
        _, f, K = _total(model, u, stack, floor)
        g = space.reduce(f); res = float(np.linalg.norm(g))
        small = res <= tol * max(float(np.linalg.norm(f)), 1e-12) + floor_N(K, extent + float(np.abs(u).max()))
        du, fac, stable, branch = None, None, False, ""
        if use_krylov and not small and last_plain is not None:
            q = krylov_solve(space, K, last_plain, -g)
            if q is not None and float(g @ q) < 0.0:
                du, branch = q, "gmres"
        if du is None:
            last_plain = None
            plain = small or mu_last <= PLAIN_MU
            fac = space.factorize(K) if plain else None
            stable = plain and fac.lu is not None and not fac.singular and fac.negative == 0
            if small and stable:
                why = "converged"; break
        if it == max_iterations: break
        neg = fac.negative if fac is not None and fac.lu is not None else None
        if du is not None: pass
        elif stable:
            last_plain = fac; du = -fac.solve(g); branch = "newton"
        elif small:
            _, mode = softest_mode(fac)
            if mode is None: why = "saddle without mode"; break
            du = 1e-3 * max_move_mm * mode / np.abs(mode).max(); branch = "saddle"
            if energy(model, u - space.expand(du), stack, floor) < energy(model, u + space.expand(du), stack, floor): du = -du
        else:
            diag = K.diagonal(); floor_diag = 1e-3 * float(np.abs(diag).mean()); every = np.arange(len(diag))
            mu, shifted = max(mu_last * 0.1, 1e-6) if decaying else mu_last, None; first = mu
            while mu < 1e3:
                shift = sp.csr_array((mu * (np.abs(diag) + floor_diag), (every, every)), shape=K.shape)
                shifted = space.factorize(sp.csr_array(K + shift))
                if shifted.lu is not None and not shifted.singular and shifted.negative == 0: break
                mu *= 10.0
            else:
                why = "shift >= 1e3"; break
            mu_last, decaying = mu, mu == first; du = -shifted.solve(g); branch = f"shift mu={mu:.0e}"
        big = float(np.abs(du).max())
        if big > max_move_mm: du *= max_move_mm / big
        slope = float(g @ du); alpha = 1.0; refused = 0
        for _ in range(30):
            trial = u + space.expand(alpha * du); e_try = energy(model, trial, stack, floor)
            ok_floor = floor is None or floor.allows(u, trial, model)
            if ok_floor and e_try <= e + 1e-4 * alpha * min(slope, 0.0) + 1e-13 * abs(e): break
            refused += (not ok_floor); alpha *= 0.5
        else:
            why = f"line search failed (30 halvings, {refused} refused by the floor guard)"; 
            if log is not None: log.append((it, e, res, small, neg, branch, big, 0.0, refused, slope))
            break
        if log is not None: log.append((it, e, res, small, neg, branch, big, alpha, refused, slope))
        u, e = trial, e_try
    return u, why, it

def families(u, space):
    x = model.x0 + u.reshape(-1, 3); n = model.n_dofs; out = {}
    S, dofs = model._assembly
    p, q = model.bars.T; d = x[q] - x[p]; L = np.linalg.norm(d, axis=1); t = model.bar_k * (L - model.bar_rest_mm)
    fq = t[:, None] * d / L[:, None]; fb = np.concatenate([-fq, fq], axis=1).ravel()
    th, gr, _ = dihedral_derivatives(x, model.hinges); fh = ((model.hinge_k * (th - model.hinge_rest))[:, None] * gr).ravel()
    parts = [("bars", fb), ("hinges", fh)]
    if len(model.stops): parts.append(("walls' stops", _stop_terms(model, x)[1]))
    if len(model.webs): parts.append(("membranes", _web_terms(model, x)[1]))
    off = 0
    for name, v in parts:
        out[name] = np.bincount(dofs[off:off + len(v)], weights=v, minlength=n); off += len(v)
    # floor split: fold limits / triangle floor
    e, ftot, pp = _pressed_terms(floor, model, u)
    ffold = np.zeros(n)
    for (kind, rows), dd, _ in pp:
        if kind == "fold":
            ffold = _fold_terms(floor, x, rows, n)[1]
    out["fold limits"] = ffold; out["strips' floor"] = ftot - ffold
    if stack is not None:
        e2, f2, _ = contact.stack_terms(stack, u); out["stack"] = f2 if f2 is not None else np.zeros(n)
    tot = sum(out.values())
    _, f, _ = _total(model, u, stack, floor)
    return {k: float(np.linalg.norm(space.reduce(v))) for k, v in out.items()}, float(np.linalg.norm(space.reduce(f))), float(np.linalg.norm(space.reduce(tot - f)))

def report(u, space, label):
    fam, res, chk = families(u, space)
    print(f"[{label}] residual |g| {res:.4g} N (families sum check {chk:.2g}); energy {energy(model, u, stack, floor):.6g}")
    print("   by family |g|:", ", ".join(f"{k} {v:.3g}" for k, v in sorted(fam.items(), key=lambda kv: -kv[1])))
    h = floor.heights_mm(u, model) / floor.floor_mm
    w, hh = flattest_hinge(model, u)
    x = model.x0 + u.reshape(-1, 3)
    over = np.maximum(stop_folds(model, x) - model.stop_angle, 0) if len(model.stops) else np.zeros(0)
    print(f"   triangles: min height/floor {h.min():.3f} ({(h < 1).sum()} pressed, {(h < 0.2).sum()} under 0.2); flattest hinge {w} wing {hh:.3g} mm; "
          f"fold limits over: {(floor.fold_overs(u, model) > 0).sum()} (max {floor.fold_overs(u, model).max():.3g} rad); stops over: {(over > 0).sum()} (max {over.max() if over.size else 0:.3g} rad)")
    # node with biggest reduced residual
    g = np.zeros(model.n_dofs); _, f, _ = _total(model, u, stack, floor); g = space.expand(space.reduce(f)) if space.T is None else np.zeros(model.n_dofs)
    node = int(np.argmax(np.linalg.norm(g.reshape(-1, 3), axis=1)))
    print(f"   largest nodal residual: node {node} {np.linalg.norm(g.reshape(-1, 3)[node]):.3g} N; moved {np.linalg.norm(u.reshape(-1,3)[node]):.3g} mm")
    return node


def membranes(u, label):
    x = model.x0 + u.reshape(-1, 3); r = model.web_lengths(x) / model.web_rest_mm
    delta = model.web_lengths(x) - model.web_rest_mm; t = np.einsum("wpq,wq->wp", model.web_q, delta)
    bad = np.argwhere(r < 1e-3)
    _, f, K = _total(model, u, stack, floor)
    print(f"   [{label}] floor_N {floor_N(K, extent_mm(model) + float(np.abs(u).max())):.4g} N; membrane pairs under 1e-3 of their rest: "
          + ", ".join(f"web {w} pair {q} nodes {tuple(int(n) for n in model.webs[w][model.web_pairs[w, q]])} L/L0 {r[w, q]:.2g} force {t[w, q]:.3g} N"
                      for w, q in bad))


def save(path):
    import pickle
    from yoshifab.mechanics import loadtests, presets
    from yoshifab.params import load_profile, make_params
    jump = contact._jump

    def keep(model, c, u, f, active, s_new, stack, tol, floor=None):
        r = jump(model, c, u, f, active, s_new, stack, tol, floor)
        if not isinstance(r, tuple) and not os.path.exists(path):
            with open(path, "wb") as fh:
                pickle.dump(dict(model=model, c=c, u=u, f=f, active=active, s_new=s_new, stack=stack, tol=tol,
                                 floor=floor), fh)
        return r

    contact._jump = keep
    got = {}

    def stroke(model, *a, **kw):
        got["model"], got["path"] = model, contact.plate_stroke(model, *a, **kw)
        return got["path"]

    loadtests.plate_stroke = stroke
    p, kw = presets.preset(make_params(load_profile("table2")), "membrane")
    c0 = time.process_time()
    doc = loadtests.compression(p, stroke_mm=70, **kw)
    print(f"{time.process_time() - c0:.1f} s CPU; first limit {doc['first_limit']}; stopped: {doc['stopped']}")
    print("jumps (travel, load before, after):", [(round(j["displacement_mm"], 4), round(j["load_N"], 2),
                                                  round(j["to_load_N"], 2)) for j in doc["jumps"]])
    m, path = got["model"], got["path"]
    for d, F, u in zip(path.displacement_mm, path.load_N, path.u):
        r = m.web_lengths(m.x0 + u.reshape(-1, 3)) / m.web_rest_mm
        print(f"  travel {d:.5f} mm  load {F:7.3f} N  shortest membrane pair {r.min():.3g} of its rest")

if __name__ == "__main__":
    if sys.argv[1] == "--save":
        save(sys.argv[2])
        sys.exit()
    D = pickle.load(open(sys.argv[1], "rb"))
    model, c, stack, floor, tol = D["model"], D["c"], D["stack"], D["floor"], D["tol"]
    sys.argv = sys.argv[1:]
    mode = sys.argv[1] if len(sys.argv) > 1 else "default"
    u, f, active, s_new = D["u"], D["f"], D["active"], D["s_new"]
    act = active | (c.z0 + u[c.dofs] > c.z_plate0 - s_new)
    print("s_new", s_new, "active", int(active.sum()), "/", len(active), "act", int(act.sum()))
    sp0 = c.space(act); u0 = c.place(u, act, s_new)
    report(u, sp0, "the last plate state (its own travel)"); membranes(u, "the last plate state")
    report(u0, sp0, "placed at s_new (descent start)")
    kw = dict(max_iterations=int(sys.argv[2]) if len(sys.argv) > 2 else 400, use_krylov=(mode != "nokrylov"))
    log = []; c0 = time.process_time()
    uend, why, it = descent(sp0, u0, log=log, **kw)
    print(f"descent {mode} {kw}: ended '{why}' after {it} iterations, {time.process_time()-c0:.1f} s CPU")
    for row in log[:5] + [None] + log[-25:]:
        if row is None: print("   ..."); continue
        it_, e, res, small, neg, branch, big, alpha, refused, slope = row
        print(f"   it {it_:4d} E {e:.9g} |g| {res:.3e} small {small} neg {neg} {branch:14s} |du|max {big:.3g} alpha {alpha:.3g} refused {refused} slope {slope:.3g}")
    E = np.array([r[1] for r in log]); R = np.array([r[2] for r in log]); A = np.array([r[7] for r in log])
    br = {}
    for r in log: br[r[5].split("=")[0]] = br.get(r[5].split("=")[0], 0) + 1
    print("   branches:", br, "alpha<1:", int((A < 1).sum()), "alpha<1e-3:", int((A < 1e-3).sum()))
    for k in (0, 50, 100, 200, 300, len(E) - 1):
        if k < len(E): print(f"   at it {k}: E {E[k]:.9g} |g| {R[k]:.3e}")
    report(uend, sp0, "where the descent ended"); membranes(uend, "where the descent ended")
