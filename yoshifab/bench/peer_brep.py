"""The peer a user would otherwise pick: the same sheet as a B-rep in build123d.

Optional (``pip install build123d``, the ``bench`` extra), for the benchmark only. The sheet is
the one ``yoshifab build --modules M --segments 1`` makes, rhombus names included (its end kinds
and marks: ``pipeline.default_sheet``). Each layer's plan region (the regions yoshifab builds
from) becomes build123d faces, extruded to its heights; each material's slabs are fused in one
batched boolean (OCCT) and written as STL. It prints its timings and each solid's volume (OCCT's),
which equal yoshifab's solids' to round-off: the same sheet, not a simpler one.

    python -m yoshifab.bench.peer_brep MODULES DIR
"""

from __future__ import annotations

import sys
import time


def brep_sheet(modules: int, stl_dir: str) -> dict:
    """Build the default design with ``modules`` modules (one sheet) in build123d; timings in seconds
    and each material's volume (mm^3)."""
    from build123d import Face, Location, Vector, Wire, export_stl, extrude

    from ..params import default_params
    from ..pattern import layout
    from ..pipeline import default_sheet
    from ..regions import sheet_regions
    from dataclasses import replace
    import shapely

    t0 = time.perf_counter()
    p = default_params(modules=modules)
    pat = layout(p)
    reg = sheet_regions(p, pat, layout(replace(p, modules=1)), default_sheet(p))
    t1 = time.perf_counter()

    def faces(region):
        for poly in shapely.get_parts(shapely.orient_polygons(region)):
            outer = Wire.make_polygon([Vector(x, y, 0) for x, y in list(poly.exterior.coords)[:-1]], close=True)
            inner = [Wire.make_polygon([Vector(x, y, 0) for x, y in list(r.coords)[:-1]], close=True)
                     for r in poly.interiors]
            yield Face(outer, inner)

    volumes = {}
    for material, slabs in reg.layers(p).items():
        solids = []
        for z0, z1, region in slabs:
            for f in faces(region):
                solids.append(extrude(f, amount=z1 - z0).moved(Location((0, 0, z0))))
        body = solids[0].fuse(*solids[1:]) if len(solids) > 1 else solids[0]
        export_stl(body, f"{stl_dir}/{material}.stl")
        volumes[material] = body.volume
    t2 = time.perf_counter()
    return {"regions_s": t1 - t0, "brep_s": t2 - t1, "volume_mm3": volumes}


if __name__ == "__main__":  # python -m yoshifab.bench.peer_brep MODULES DIR
    print(brep_sheet(int(sys.argv[1]), sys.argv[2]))
