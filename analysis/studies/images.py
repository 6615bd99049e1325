"""The run images of one scene of an experiment written with `write_images`, and where its reference is."""
import os

from ..results import fail, load_json


def scene_images(experiment, scene):
    """(the folder of the scene's images, the manifest's reference entry, the reference cache beside the
    experiment); a folder that is not such an experiment exits 2 with one line."""
    images = os.path.join(experiment, "images", scene)
    manifest_path = os.path.join(experiment, "manifest.json")
    if not os.path.isdir(images) or not os.path.isfile(manifest_path):
        fail(f"{experiment}: expected an experiment folder with manifest.json and images/{scene}/")
    try:
        ref_entry = load_json(manifest_path).get("references", {}).get(scene)
    except (ValueError, AttributeError) as e:
        fail(f"{manifest_path}: expected an experiment's manifest ({e})")
    if ref_entry is None:
        fail(f"{manifest_path}: /references/{scene}: expected the scene's reference")
    return images, ref_entry, os.path.join(os.path.dirname(os.path.abspath(experiment)), "cache")
