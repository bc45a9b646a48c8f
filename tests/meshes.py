"""Mesh files for tests: boxes as OBJ (each box an object of its own) and STL."""
import numpy as np

# A box's corners, index 4 sx + 2 sy + sz for the signs (-, +), and its faces, outward.
QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]


def box_corners(size_m, centre_m) -> np.ndarray:
    half = np.asarray(size_m) / 2.0
    return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half \
        + np.asarray(centre_m)


def write_obj(path, boxes, drop_face=False):
    """Each box an OBJ object of its own, as a V-HACD file holds its convex pieces."""
    lines, base = [], 1
    for k, (size, centre) in enumerate(boxes):
        lines.append(f"o piece{k}")
        lines += ["v %r %r %r" % tuple(map(float, p)) for p in box_corners(size, centre)]
        for q in QUADS[1:] if drop_face else QUADS:
            lines.append("f " + " ".join(str(base + i) for i in q))
        base += 8
    path.write_text("\n".join(lines) + "\n")


def box_triangles(size_m, centre_m) -> np.ndarray:
    v = box_corners(size_m, centre_m)
    return np.array([[v[q[0]], v[q[i]], v[q[i + 1]]] for q in QUADS for i in (1, 2)])


def write_stl(path, size_m, centre_m, binary=True):
    tris = box_triangles(size_m, centre_m)
    if binary:
        rec = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        rec["v"] = tris
        path.write_bytes(b"\0" * 80 + np.uint32(len(tris)).tobytes() + rec.tobytes())
    else:
        body = "".join("facet normal 0 0 0\nouter loop\n" + "".join(
            "vertex %r %r %r\n" % tuple(map(float, p)) for p in t) + "endloop\nendfacet\n"
            for t in tris)
        path.write_text(f"solid box\n{body}endsolid box\n")
