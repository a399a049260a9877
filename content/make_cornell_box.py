#!/usr/bin/env python3
"""Writes content/cornell-box.gltf: the Cornell Box (Cornell University Program of Computer
Graphics, "Cornell Box Data", http://www.graphics.cornell.edu/online/box/data.html) as one
self-contained glTF 2.0 file (docs/design.md, "The built-in Cornell Box", says what it holds).

- Geometry: the published vertex lists, in millimetres, in the published order. Each quad
  (v0 v1 v2 v3) becomes triangles (v0 v1 v2) and (v0 v2 v3); with glTF's counter-clockwise
  front faces, walls face into the box and block faces out of their block. The red wall is
  not planar, which the two-triangle split handles. Block bottom faces are NOT included
  (they are not published and lie on the floor, unseen and unlit).
- No NORMAL attribute: glTF loaders must then use flat normals, which is exact here (a
  per-quad normal would be wrong for the non-planar red wall).
- Reflectances: Mitsuba's cbox_rgb.xml RGB values; the luminaire's reflectance too.
- Light: the published 130 x 105 mm quad, lowered 0.5 mm below the ceiling as Mitsuba does,
  facing down, radiance (18.387, 10.9873, 2.75357) written as a normalised emissiveFactor
  times KHR_materials_emissive_strength. Node extras {"bounce_area_light": true} make bounce
  load it as an area light as well as emissive triangles.
- Camera: position (278, 273, -800), looking along +Z, up +Y, yfov 2 atan(12.5 / 35), aspect 1.

Standard library only. Run: python3 content/make_cornell_box.py
"""
import base64
import json
import math
import os
import struct

# Published vertex lists (mm), one list of quads per surface.
FLOOR = [[(552.8, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 559.2), (549.6, 0.0, 559.2)]]
LIGHT_Y = 548.8 - 0.5  # Mitsuba lowers the luminaire by 0.5 mm to avoid coplanar surfaces
LIGHT = [[(343.0, LIGHT_Y, 227.0), (343.0, LIGHT_Y, 332.0), (213.0, LIGHT_Y, 332.0), (213.0, LIGHT_Y, 227.0)]]
CEILING = [[(556.0, 548.8, 0.0), (556.0, 548.8, 559.2), (0.0, 548.8, 559.2), (0.0, 548.8, 0.0)]]
BACK_WALL = [[(549.6, 0.0, 559.2), (0.0, 0.0, 559.2), (0.0, 548.8, 559.2), (556.0, 548.8, 559.2)]]
RIGHT_WALL = [[(0.0, 0.0, 559.2), (0.0, 0.0, 0.0), (0.0, 548.8, 0.0), (0.0, 548.8, 559.2)]]  # green
LEFT_WALL = [[(552.8, 0.0, 0.0), (549.6, 0.0, 559.2), (556.0, 548.8, 559.2), (556.0, 548.8, 0.0)]]  # red
SHORT_BLOCK = [
    [(130.0, 165.0, 65.0), (82.0, 165.0, 225.0), (240.0, 165.0, 272.0), (290.0, 165.0, 114.0)],
    [(290.0, 0.0, 114.0), (290.0, 165.0, 114.0), (240.0, 165.0, 272.0), (240.0, 0.0, 272.0)],
    [(130.0, 0.0, 65.0), (130.0, 165.0, 65.0), (290.0, 165.0, 114.0), (290.0, 0.0, 114.0)],
    [(82.0, 0.0, 225.0), (82.0, 165.0, 225.0), (130.0, 165.0, 65.0), (130.0, 0.0, 65.0)],
    [(240.0, 0.0, 272.0), (240.0, 165.0, 272.0), (82.0, 165.0, 225.0), (82.0, 0.0, 225.0)],
]
TALL_BLOCK = [
    [(423.0, 330.0, 247.0), (265.0, 330.0, 296.0), (314.0, 330.0, 456.0), (472.0, 330.0, 406.0)],
    [(423.0, 0.0, 247.0), (423.0, 330.0, 247.0), (472.0, 330.0, 406.0), (472.0, 0.0, 406.0)],
    [(472.0, 0.0, 406.0), (472.0, 330.0, 406.0), (314.0, 330.0, 456.0), (314.0, 0.0, 456.0)],
    [(314.0, 0.0, 456.0), (314.0, 330.0, 456.0), (265.0, 330.0, 296.0), (265.0, 0.0, 296.0)],
    [(265.0, 0.0, 296.0), (265.0, 330.0, 296.0), (423.0, 330.0, 247.0), (423.0, 0.0, 247.0)],
]

# Mitsuba cbox_rgb.xml reflectances and emitter radiance (linear RGB).
WHITE = (0.885809, 0.698859, 0.666422)
GREEN = (0.105421, 0.37798, 0.076425)
RED = (0.570068, 0.0430135, 0.0443706)
LUMINAIRE = (0.936461, 0.740433, 0.705267)
LIGHT_RADIANCE = (18.387, 10.9873, 2.75357)

# (mesh/node name, quads, material index, is area light)
SURFACES = [
    ("floor", FLOOR, 0, False),
    ("ceiling", CEILING, 0, False),
    ("backWall", BACK_WALL, 0, False),
    ("rightWall", RIGHT_WALL, 1, False),
    ("leftWall", LEFT_WALL, 2, False),
    ("shortBlock", SHORT_BLOCK, 0, False),
    ("tallBlock", TALL_BLOCK, 0, False),
    ("light", LIGHT, 3, True),
]


def material(name, colour, emissive=None):
    m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": list(colour) + [1.0],
                                                 "metallicFactor": 0.0, "roughnessFactor": 1.0}}
    if emissive:
        peak = max(emissive)
        m["emissiveFactor"] = [c / peak for c in emissive]
        m["extensions"] = {"KHR_materials_emissive_strength": {"emissiveStrength": peak}}
    return m


def build():
    binary = bytearray()
    buffer_views, accessors, meshes, nodes = [], [], [], []

    def add_view(data, target):
        while len(binary) % 4:
            binary.append(0)
        buffer_views.append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(data), "target": target})
        binary.extend(data)
        return len(buffer_views) - 1

    for name, quads, mat, is_light in SURFACES:
        positions = [v for quad in quads for v in quad]
        indices = []
        for q in range(len(quads)):
            b = 4 * q
            indices += [b, b + 1, b + 2, b, b + 2, b + 3]
        pos_view = add_view(b"".join(struct.pack("<3f", *v) for v in positions), 34962)
        idx_view = add_view(struct.pack("<%dH" % len(indices), *indices), 34963)
        f32 = [[struct.unpack("<f", struct.pack("<f", c))[0] for c in v] for v in positions]
        accessors.append({"bufferView": pos_view, "componentType": 5126, "count": len(positions), "type": "VEC3",
                          "min": [min(v[i] for v in f32) for i in range(3)],
                          "max": [max(v[i] for v in f32) for i in range(3)]})
        accessors.append({"bufferView": idx_view, "componentType": 5123, "count": len(indices), "type": "SCALAR"})
        meshes.append({"name": name, "primitives": [
            {"attributes": {"POSITION": len(accessors) - 2}, "indices": len(accessors) - 1, "material": mat}]})
        node = {"name": name, "mesh": len(meshes) - 1}
        if is_light:
            node["extras"] = {"bounce_area_light": True}
        nodes.append(node)

    # glTF cameras look along their local -Z: turn 180 degrees about +Y to look along +Z.
    nodes.append({"name": "camera", "camera": 0, "translation": [278.0, 273.0, -800.0],
                  "rotation": [0.0, 1.0, 0.0, 0.0]})
    while len(binary) % 4:
        binary.append(0)

    return {
        "asset": {"version": "2.0", "generator": "bounce content/make_cornell_box.py",
                  "copyright": "Geometry and camera: Cornell University Program of Computer Graphics; "
                               "RGB values: Mitsuba cbox_rgb.xml",
                  "extras": {"units": "millimetres"}},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "Cornell Box", "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [material("white", WHITE), material("green", GREEN), material("red", RED),
                      material("light", LUMINAIRE, LIGHT_RADIANCE)],
        "cameras": [{"name": "cornell", "type": "perspective",
                     "perspective": {"yfov": 2.0 * math.atan(12.5 / 35.0), "aspectRatio": 1.0, "znear": 10.0}}],
        "accessors": accessors,
        "bufferViews": buffer_views,
        "buffers": [{"byteLength": len(binary),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(binary)).decode()}],
    }


if __name__ == "__main__":
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "cornell-box.gltf")
    with open(out, "w") as f:
        json.dump(build(), f, indent=1)
        f.write("\n")
    print("wrote", out)
