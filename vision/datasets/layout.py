"""The Washington RGB-D Object Dataset layout, shared by its reader and the world generator.

::

    rgbd-dataset/<category>/<category>_<n>/<category>_<n>_<video>_<frame>_crop.png       8-bit RGB
                                           <category>_<n>_<video>_<frame>_depthcrop.png  16-bit mm
                                           <category>_<n>_<video>_<frame>_maskcrop.png   object mask
                                           <category>_<n>_<video>_<frame>_loc.txt        "left,top"

>>> view_stem("coffee_mug_3", 2, 17)
'coffee_mug_3_2_17'
>>> parse_instance("coffee_mug_3")
('coffee_mug', 3)
>>> parse_view_file("coffee_mug_3_2_17_depthcrop.png", "coffee_mug_3")
(2, 17, 'depthcrop')
"""

from __future__ import annotations

import re

__all__ = [
    "DATASET_FOLDER",
    "SUFFIXES",
    "WASHINGTON_CATEGORIES",
    "instance_name",
    "parse_instance",
    "parse_view_file",
    "view_stem",
]

#: The top folder of the dataset, as distributed.
DATASET_FOLDER = "rgbd-dataset"

#: File suffix per channel (file name = view stem + "_" + suffix).
SUFFIXES = {"rgb": "crop.png", "depth": "depthcrop.png", "mask": "maskcrop.png", "loc": "loc.txt"}

#: The 51 category ids of the Washington RGB-D Object Dataset (Lai et al. 2011), as folder names.
WASHINGTON_CATEGORIES = (
    "apple", "ball", "banana", "bell_pepper", "binder", "bowl", "calculator", "camera", "cap",
    "cell_phone", "cereal_box", "coffee_mug", "comb", "dry_battery", "flashlight", "food_bag",
    "food_box", "food_can", "food_cup", "food_jar", "garlic", "glue_stick", "greens", "hand_towel",
    "instant_noodles", "keyboard", "kleenex", "lemon", "lightbulb", "lime", "marker", "mushroom",
    "notebook", "onion", "orange", "peach", "pear", "pitcher", "plate", "pliers", "potato",
    "rubber_eraser", "scissors", "shampoo", "soda_can", "sponge", "stapler", "tomato", "toothbrush",
    "toothpaste", "water_bottle",
)

_INSTANCE = re.compile(r"^(?P<category>[a-z][a-z0-9_]*?)_(?P<n>\d+)$")
_VIEW = re.compile(r"^_(?P<video>\d+)_(?P<frame>\d+)_(?P<suffix>crop\.png|depthcrop\.png|maskcrop\.png|loc\.txt)$")


def instance_name(category: str, n: int) -> str:
    return f"{category}_{n}"


def parse_instance(name: str) -> tuple[str, int]:
    """``"<category>_<n>"`` to (category, n); ValueError for other names."""
    match = _INSTANCE.match(name)
    if not match:
        raise ValueError(f"{name!r} is not an instance name of the form <category>_<n>")
    return match["category"], int(match["n"])


def view_stem(instance: str, video: int, frame: int) -> str:
    return f"{instance}_{video}_{frame}"


def parse_view_file(filename: str, instance: str) -> tuple[int, int, str] | None:
    """(video, frame, channel suffix without extension) of a view file, None for other files."""
    if not filename.startswith(instance):
        return None
    match = _VIEW.match(filename[len(instance):])
    if not match:
        return None
    return int(match["video"]), int(match["frame"]), match["suffix"].split(".")[0]
