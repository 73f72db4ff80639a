"""NAME-preview.png: the layers in plan view and an oblique view of the solids.

matplotlib is imported here only, so builds without ``--preview`` never pay
for it.
"""

from __future__ import annotations

import io

import numpy as np
import shapely


def _patches(region, **style):
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    out = []
    for poly in shapely.get_parts(shapely.orient_polygons(region)):
        verts, codes = [], []
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            verts.extend(c)
            codes.extend([Path.MOVETO] + [Path.LINETO] * (len(c) - 2) + [Path.CLOSEPOLY])
        out.append(PathPatch(Path(verts, codes), **style))
    return out


def _shade(normals, base_rgb):
    light = np.array([-0.4, -0.5, 0.77])
    k = 0.45 + 0.55 * np.clip(normals @ (light / np.linalg.norm(light)), 0, 1)
    return np.clip(np.asarray(base_rgb)[None, :] * k[:, None], 0, 1)


def preview_png(build, dpi: int = 110) -> bytes:
    """A two-panel picture of a build, as PNG bytes (deterministic metadata)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    p, r = build.params, build.regions
    tpu, nylon = to_rgb(p.tpu.color), to_rgb(p.nylon.color)
    fig = plt.figure(figsize=(13, 4.8), dpi=dpi)
    ax = fig.add_subplot(1, 2, 1)
    layers = [
        (r.base, dict(facecolor=tuple(0.55 + 0.45 * np.array(tpu)), edgecolor="none", label="TPU base")),
        (r.walls, dict(facecolor=tpu, edgecolor="none", label="TPU walls")),
        (r.nylon, dict(facecolor=nylon, edgecolor="#6b5d3a", linewidth=0.3, label=f"{p.nylon.name} facets")),
    ]
    for region, style in layers:
        for k, patch in enumerate(_patches(region, **style)):
            if k:
                patch.set_label(None)
            ax.add_patch(patch)
    ax.set_xlim(*(lambda b: (b[0] - 2, b[2] + 2))(shapely.union(r.base, r.nylon).bounds))
    ax.set_ylim(*(lambda b: (b[1] - 2, b[3] + 2))(r.base.bounds))
    ax.set_aspect("equal")
    ax.set_xlabel("x, mm (around the tube)")
    ax.set_ylabel("y, mm (along the boom)")
    ax.set_title(f"{build.name}: plan (cover hidden)", fontsize=10)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)

    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    lift = max(build.solids["tpu"].bounds[1][:2]) / 12  # exploded: the nylon lifted out of its pocket
    for s, rgb, dz in ((build.solids["tpu"], tpu, 0.0), (build.solids["nylon"], nylon, lift)):
        tri = s.vertices[s.triangles] + (0.0, 0.0, dz)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-30
        ax3.add_collection3d(Poly3DCollection(tri, facecolors=_shade(n, rgb), edgecolors="none"))
    lo, hi = build.solids["tpu"].bounds
    lo = np.minimum(lo, build.solids["nylon"].bounds[0])
    span = hi - lo
    ax3.set_xlim(lo[0], hi[0])
    ax3.set_ylim(lo[1], hi[1])
    ax3.set_zlim(0, 1.6 * lift)
    ax3.set_box_aspect((span[0], span[1], 1.6 * lift), zoom=0.95)
    ax3.set_proj_type("ortho")
    ax3.view_init(elev=32, azim=-60)
    ax3.set_axis_off()
    ax3.set_title(f"{p.tpu.name} body and {p.nylon.name} facets (lifted out), z exaggerated", fontsize=10)
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.1, top=0.93, wspace=0.02)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
