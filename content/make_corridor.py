#!/usr/bin/env python3
"""Writes content/corridor-N.gltf: N rooms in a row along +X, joined by doors, as one
self-contained glTF 2.0 file per N (docs/corridor.md says what it holds and why).

- Units: metres (asset extras). +Y up. Room i's interior is x in [i * 4.2, i * 4.2 + 4],
  y in [0, 3], z in [0, 4]; the walls between rooms are 0.2 m thick.
- Door: an opening 1 m wide (z in [1.5, 2.5]) and 2.1 m high through every shared wall; the
  passage through the wall has its own floor, jambs and lintel.
- The mesh is the boundary of the air inside: one closed, consistently wound surface whose
  front faces (counter-clockwise, glTF's rule) all face into the rooms. Every edge is shared
  by exactly two triangles (no T-junctions: floors and walls are split where a door's edges
  meet them), so no ray from inside can leave or see the back of a surface, and the two
  sides of a shared wall are separate surfaces 0.2 m apart. No NORMAL attribute: flat
  normals, exact for flat walls.
- Lights: every room i with i % 3 != 2 has a white 1 m x 1 m area light in the middle of its
  ceiling, 3 mm below it (as the Cornell Box's light sits below its ceiling), facing down,
  with node extras {"bounce_area_light": true}. Rooms 2, 5, 8, ... are dark: lit only
  through their doors by the lit rooms on either side.
- Materials: diffuse, no albedo above 0.8: white walls and ceiling, a grey floor, and side
  walls in four colours that change from room to room, so colour bleeding shows.
- Camera: in room 0 at (0.4, 1.6, 2) (eye height), looking along +X through the doors.
- --plain-emitters writes corridor-N-plain.gltf instead, the same scene with the lights as
  plain emissive quads (no bounce_area_light): all their light then comes through the
  radiosity, none is shaded analytically, and no renderer limit on the number of lights
  applies (docs/corridor.md).
- Deterministic: the same bytes on every run (content/camera-paths/corridor-walk.json is the
  matching camera path).

Standard library only. Run: python3 content/make_corridor.py [N ...] [--out DIR] [--check]
(N defaults to 4 16 64; --check compares the files with what the script would write).
"""
import argparse
import base64
import json
import math
import os
import struct
import sys

ROOM_LENGTH = 4.0  # x, along the corridor
ROOM_WIDTH = 4.0  # z
ROOM_HEIGHT = 3.0  # y
WALL = 0.2  # thickness of the wall between two rooms
DOOR_Z = (1.5, 2.5)  # the door's sides, centred in the wall
DOOR_HEIGHT = 2.1
LIGHT_SIZE = 1.0  # square, centred in the ceiling
LIGHT_DROP = 0.003  # below the ceiling, so the two surfaces are not coplanar
LIGHT_RADIANCE = 8.0  # white, W / (m^2 sr)
DEFAULT_ROOMS = (4, 16, 64)
MAX_ROOMS = 1024

# Linear RGB reflectances, all channels at most 0.8.
WHITE = (0.75, 0.75, 0.75)
FLOOR = (0.5, 0.45, 0.4)
RED = (0.75, 0.12, 0.1)
GREEN = (0.15, 0.6, 0.15)
BLUE = (0.15, 0.25, 0.7)
YELLOW = (0.75, 0.65, 0.2)
LUMINAIRE = (0.78, 0.78, 0.78)
PALETTE = ["red", "green", "blue", "yellow"]  # side walls, by room
MATERIALS = [("white", WHITE), ("floor", FLOOR), ("red", RED), ("green", GREEN), ("blue", BLUE),
             ("yellow", YELLOW)]
LIGHT_MATERIAL = len(MATERIALS)


def is_dark(room):
    return room % 3 == 2


def room_start(room):
    return room * (ROOM_LENGTH + WALL)


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def facing(tri, normal):
    """The triangle wound counter-clockwise as seen from the side `normal` points to."""
    n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]))
    return tri if sum(x * y for x, y in zip(n, normal)) > 0 else (tri[0], tri[2], tri[1])


def plane_triangles(polygon_tris, to_3d, normal):
    return [facing(tuple(to_3d(*p) for p in tri), normal) for tri in polygon_tris]


def rect(u0, u1, v0, v1):
    """Two triangles over [u0, u1] x [v0, v1] in a plane's 2-D coordinates."""
    return [((u0, v0), (u1, v0), (u1, v1)), ((u0, v0), (u1, v1), (u0, v1))]


def cross_wall(door):
    """A wall across the corridor in (z, y): its bottom edge split where the floor's strips
    meet it, with the door cut out or not. Triangles chosen so that no vertex lies inside
    another triangle's edge."""
    z0, z1 = DOOR_Z
    a, b, e, f = (0.0, 0.0), (z0, 0.0), (z1, 0.0), (ROOM_WIDTH, 0.0)
    g, h = (ROOM_WIDTH, ROOM_HEIGHT), (0.0, ROOM_HEIGHT)
    if not door:
        return [(a, b, h), (b, g, h), (b, e, g), (e, f, g)]
    c, d = (z0, DOOR_HEIGHT), (z1, DOOR_HEIGHT)
    return [(a, b, c), (a, c, h), (h, c, d), (h, d, g), (d, e, f), (d, f, g)]


def room_surfaces(room, rooms):
    """{material name: triangles} of room `room`, with the passage through its east wall."""
    x0 = room_start(room)
    x1 = x0 + ROOM_LENGTH
    z0, z1 = DOOR_Z
    out = {"white": [], "floor": [], PALETTE[room % 4]: [], PALETTE[(room + 2) % 4]: []}
    for lo, hi in ((0.0, z0), (z0, z1), (z1, ROOM_WIDTH)):  # strips: the door's sides split the floor
        out["floor"] += plane_triangles(rect(x0, x1, lo, hi), lambda x, z: (x, 0.0, z), (0, 1, 0))
    out["white"] += plane_triangles(rect(x0, x1, 0.0, ROOM_WIDTH), lambda x, z: (x, ROOM_HEIGHT, z), (0, -1, 0))
    out[PALETTE[room % 4]] += plane_triangles(rect(x0, x1, 0.0, ROOM_HEIGHT), lambda x, y: (x, y, 0.0), (0, 0, 1))
    out[PALETTE[(room + 2) % 4]] += plane_triangles(rect(x0, x1, 0.0, ROOM_HEIGHT),
                                                    lambda x, y: (x, y, ROOM_WIDTH), (0, 0, -1))
    out["white"] += plane_triangles(cross_wall(room > 0), lambda z, y: (x0, y, z), (1, 0, 0))
    out["white"] += plane_triangles(cross_wall(room + 1 < rooms), lambda z, y: (x1, y, z), (-1, 0, 0))
    if room + 1 < rooms:
        x2 = room_start(room + 1)
        out["floor"] += plane_triangles(rect(x1, x2, z0, z1), lambda x, z: (x, 0.0, z), (0, 1, 0))
        out["white"] += plane_triangles(rect(x1, x2, 0.0, DOOR_HEIGHT), lambda x, y: (x, y, z0), (0, 0, 1))
        out["white"] += plane_triangles(rect(x1, x2, 0.0, DOOR_HEIGHT), lambda x, y: (x, y, z1), (0, 0, -1))
        out["white"] += plane_triangles(rect(x1, x2, z0, z1), lambda x, z: (x, DOOR_HEIGHT, z), (0, -1, 0))
    return out


def light_triangles(room):
    cx, cz, r = room_start(room) + 0.5 * ROOM_LENGTH, 0.5 * ROOM_WIDTH, 0.5 * LIGHT_SIZE
    y = ROOM_HEIGHT - LIGHT_DROP
    return plane_triangles(rect(cx - r, cx + r, cz - r, cz + r), lambda x, z: (x, y, z), (0, -1, 0))


def material(name, colour, emissive=None):
    m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": list(colour) + [1.0],
                                                 "metallicFactor": 0.0, "roughnessFactor": 1.0}}
    if emissive:
        m["emissiveFactor"] = [1.0, 1.0, 1.0]
        m["extensions"] = {"KHR_materials_emissive_strength": {"emissiveStrength": emissive}}
    return m


class Writer:
    """The binary buffer and the glTF arrays that index into it."""

    def __init__(self):
        self.binary = bytearray()
        self.buffer_views, self.accessors, self.meshes, self.nodes = [], [], [], []

    def view(self, data, target):
        while len(self.binary) % 4:
            self.binary.append(0)
        self.buffer_views.append({"buffer": 0, "byteOffset": len(self.binary), "byteLength": len(data),
                                  "target": target})
        self.binary.extend(data)
        return len(self.buffer_views) - 1

    def mesh(self, name, primitives, extras=None):
        """A mesh and its node from [(material index, triangles)]: one POSITION accessor shared
        by the primitives, one index accessor each (16-bit, in one buffer view)."""
        positions, where, index_lists = [], {}, []
        for _, tris in primitives:
            indices = []
            for tri in tris:
                for p in tri:
                    if p not in where:
                        where[p] = len(positions)
                        positions.append(p)
                    indices.append(where[p])
            index_lists.append(indices)
        f32 = [[struct.unpack("<f", struct.pack("<f", c))[0] for c in p] for p in positions]
        pos_view = self.view(b"".join(struct.pack("<3f", *p) for p in positions), 34962)
        self.accessors.append({"bufferView": pos_view, "componentType": 5126, "count": len(positions), "type": "VEC3",
                               "min": [min(p[i] for p in f32) for i in range(3)],
                               "max": [max(p[i] for p in f32) for i in range(3)]})
        pos_accessor = len(self.accessors) - 1
        idx_view = self.view(b"".join(struct.pack("<%dH" % len(ix), *ix) for ix in index_lists), 34963)
        prims, offset = [], 0
        for (mat, _), indices in zip(primitives, index_lists):
            self.accessors.append({"bufferView": idx_view, "byteOffset": offset, "componentType": 5123,
                                   "count": len(indices), "type": "SCALAR"})
            offset += 2 * len(indices)
            prims.append({"attributes": {"POSITION": pos_accessor}, "indices": len(self.accessors) - 1,
                          "material": mat})
        self.meshes.append({"name": name, "primitives": prims})
        node = {"name": name, "mesh": len(self.meshes) - 1}
        if extras:
            node["extras"] = extras
        self.nodes.append(node)


def build(rooms, area_lights=True):
    w = Writer()
    index = {name: i for i, (name, _) in enumerate(MATERIALS)}
    for room in range(rooms):
        surfaces = room_surfaces(room, rooms)
        w.mesh("room%d" % room, [(index[name], tris) for name, tris in surfaces.items()])
    for room in range(rooms):
        if not is_dark(room):
            w.mesh("light%d" % room, [(LIGHT_MATERIAL, light_triangles(room))],
                   {"bounce_area_light": True} if area_lights else None)
    # glTF cameras look along their local -Z: a quarter turn about +Y (clockwise seen from
    # above) makes that +X.
    w.nodes.append({"name": "camera", "camera": 0, "translation": [0.4, 1.6, 0.5 * ROOM_WIDTH],
                    "rotation": [0.0, -math.sqrt(0.5), 0.0, math.sqrt(0.5)]})
    while len(w.binary) % 4:
        w.binary.append(0)
    dark = [r for r in range(rooms) if is_dark(r)]
    return {
        "asset": {"version": "2.0", "generator": "bounce content/make_corridor.py",
                  "extras": {"units": "metres", "rooms": rooms, "dark_rooms": dark}},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "Corridor of %d rooms" % rooms, "nodes": list(range(len(w.nodes)))}],
        "nodes": w.nodes,
        "meshes": w.meshes,
        "materials": [material(n, c) for n, c in MATERIALS] + [material("light", LUMINAIRE, LIGHT_RADIANCE)],
        "cameras": [{"name": "corridor", "type": "perspective",
                     "perspective": {"yfov": math.radians(55.0), "znear": 0.05}}],
        "accessors": w.accessors,
        "bufferViews": w.buffer_views,
        "buffers": [{"byteLength": len(w.binary),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(w.binary)).decode()}],
    }


def text(rooms, area_lights=True):
    return (json.dumps(build(rooms, area_lights), indent=1) + "\n").encode()


def room_count(arg):
    try:
        n = int(arg)
    except ValueError:
        raise argparse.ArgumentTypeError("room count '%s' is not an integer" % arg)
    if not 1 <= n <= MAX_ROOMS:
        raise argparse.ArgumentTypeError("room count %d is not in 1..%d" % (n, MAX_ROOMS))
    return n


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description="Writes corridor-N.gltf, N rooms joined by doors.")
    parser.add_argument("rooms", nargs="*", type=room_count, help="room counts (default: 4 16 64)")
    parser.add_argument("--out", default=here, help="folder of the files (default: content/)")
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if a file differs from what the script writes")
    parser.add_argument("--plain-emitters", action="store_true",
                        help="write corridor-N-plain.gltf: the lights as plain emissive quads, not area lights")
    args = parser.parse_args(argv)
    if not os.path.isdir(args.out):
        parser.error("--out %s: no such folder" % args.out)
    stale = 0
    for rooms in args.rooms or DEFAULT_ROOMS:
        path = os.path.join(args.out, "corridor-%d%s.gltf" % (rooms, "-plain" if args.plain_emitters else ""))
        data = text(rooms, not args.plain_emitters)
        if args.check:
            try:
                with open(path, "rb") as f:
                    same = f.read() == data
            except OSError as e:
                print("%s: cannot read (%s)" % (path, e.strerror), file=sys.stderr)
                same = False
            else:
                if not same:
                    print("%s: differs from the script's output (run python3 %s to rewrite it)" %
                          (path, os.path.relpath(os.path.abspath(__file__))), file=sys.stderr)
            stale += not same
            if same:
                print("%s: up to date" % path)
        else:
            with open(path, "wb") as f:
                f.write(data)
            print("wrote", path, "(%d bytes)" % len(data))
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
