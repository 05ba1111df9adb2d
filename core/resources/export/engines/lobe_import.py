"""Unreal Engine 5 editor script of a Lobe Studio export (README.md of the export).

Run it from the editor (Tools > Execute Python Script, Python Editor Script Plugin
enabled). It imports every unreal/<category>_mip0.exr atlas of the export into
/Game/Lobe with the settings the values need: signed half floats, so HDR
compression (RGBA16F, no block compression), sRGB off, no mips, no resizing, wrap.
Slicing the atlas into layers and setting the fitted mips (unreal/<category>_mip<m>.exr)
cannot be done through Unreal's Python API; README.md says how to finish by hand.
Where the export has section 6.3's coordinate map S (unreal/synthesis.exr, finest
level only), it imports S with the same settings and nearest filtering: the shader
reads it exactly.
"""

import json
import os

import unreal

CATEGORIES = ("coefficients", "centres", "alphas")
DESTINATION = "/Game/Lobe"


def import_linear(path, texture_filter=unreal.TextureFilter.TF_DEFAULT):
    task = unreal.AssetImportTask()
    task.filename = path
    task.destination_path = DESTINATION
    task.automated = True
    task.replace_existing = True
    task.save = False
    unreal.AssetToolsHelpers.get_asset_tools().import_asset_tasks([task])
    texture = unreal.load_asset(task.imported_object_paths[0])
    texture.set_editor_property("compression_settings", unreal.TextureCompressionSettings.TC_HDR)
    texture.set_editor_property("srgb", False)
    texture.set_editor_property("mip_gen_settings", unreal.TextureMipGenSettings.TMGS_NO_MIPMAPS)
    texture.set_editor_property("never_stream", True)
    texture.set_editor_property("address_x", unreal.TextureAddress.TA_WRAP)
    texture.set_editor_property("address_y", unreal.TextureAddress.TA_WRAP)
    texture.set_editor_property("filter", texture_filter)
    unreal.EditorAssetLibrary.save_loaded_asset(texture)
    return texture


def main():
    folder = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(folder, "..", "manifest.json"), encoding="utf-8") as f:
        manifest = json.load(f)
    for category in CATEGORIES:
        path = os.path.join(folder, category + "_mip0.exr")
        if not os.path.exists(path):
            continue  # a category the export left out
        layers = len(manifest["textures"][category]["layers"])
        texture = import_linear(path)
        unreal.log("Lobe: %s: %d layers of %dx%d stacked from the top" % (
            texture.get_path_name(), layers, manifest["mips"][0]["width"],
            manifest["mips"][0]["height"]))
    synthesis = os.path.join(folder, "synthesis.exr")
    if os.path.exists(synthesis):
        texture = import_linear(synthesis, unreal.TextureFilter.TF_NEAREST)
        unreal.log("Lobe: %s: section 6.3's coordinate map S" % texture.get_path_name())


if __name__ == "__main__":
    main()
