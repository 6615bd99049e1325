"""The layout the generated scene files share (make_many_lights.py, make_corridor.py)."""
import json


def dump(s):
    """The scene as the other scene files are laid out: one line per key, one per shape."""
    head = {k: v for k, v in s.items() if k != "shapes"}
    lines = ["{"] + [f"  {json.dumps(k)}: {json.dumps(v)}," for k, v in head.items()]
    lines += ['  "shapes": [', ",\n".join(f"    {json.dumps(shape)}" for shape in s["shapes"]), "  ]", "}"]
    return "\n".join(lines)
