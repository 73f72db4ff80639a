"""Run with Debian's python3 (where python3-savitar lives): read a 3MF with
Savitar, Cura's own 3MF parser, as Cura's reader does (only 3D/3dmodel.model),
and print what it sees as JSON: unit, and per scene node its name, transform,
metadata and children with their settings and flat triangle vertices."""

import base64
import json
import sys
import zipfile

import Savitar


def node(n):
    mesh = n.getMeshData()
    return {
        "name": n.getName(),
        "transform": n.getTransformation(),
        "settings": {k: v.value for k, v in n.getSettings().items()},
        "triangles_f32": base64.b64encode(mesh.getFlatVerticesAsBytes()).decode() if mesh else "",
        "children": [node(c) for c in n.getChildren()],
    }


scene = Savitar.ThreeMFParser().parse(zipfile.ZipFile(sys.argv[1]).read("3D/3dmodel.model"))
print(json.dumps({"unit": scene.getUnit(), "nodes": [node(n) for n in scene.getSceneNodes()]}))
