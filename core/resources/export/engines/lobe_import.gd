# Godot 4 editor script of a Lobe Studio export (README.md of the export, "Godot 4"):
# builds one Texture2DArray per parameter category with the fitted mips, from
# godot/<category>_mip<m>.exr (layer L is the L-th block of rows from the top of
# each atlas). Open it in the script editor and run it (File > Run).
@tool
extends EditorScript

const CATEGORIES := ["coefficients", "centres", "alphas"]


func _run() -> void:
	var folder: String = get_script().resource_path.get_base_dir()
	var manifest: Dictionary = JSON.parse_string(FileAccess.get_file_as_string(folder.path_join("../manifest.json")))
	var mips: Array = manifest["mips"]
	var format := Image.FORMAT_RGBAH if manifest["precision"] == "half" else Image.FORMAT_RGBAF
	for category in CATEGORIES:
		if not FileAccess.file_exists(folder.path_join(category + "_mip0.exr")):
			continue  # a category the export left out
		_build_array(folder, category, mips, format)


# The layers of every mip's atlas, each layer one Image whose mipmaps are the
# fitted levels (Godot's chain, like the export's, rounds sizes down to 1 x 1).
func _build_array(folder: String, category: String, mips: Array, format: int) -> void:
	var atlases: Array[Image] = []
	for m in mips.size():
		var atlas := Image.load_from_file(folder.path_join("%s_mip%d.exr" % [category, m]))
		atlas.convert(format)
		atlases.append(atlas)
	var width: int = mips[0]["width"]
	var height: int = mips[0]["height"]
	var layers: int = atlases[0].get_height() / height
	var images: Array[Image] = []
	for layer in layers:
		var data := PackedByteArray()
		for m in mips.size():
			var h: int = mips[m]["height"]
			var w: int = mips[m]["width"]
			data.append_array(atlases[m].get_region(Rect2i(0, layer * h, w, h)).get_data())
		var has_mips: bool = mips.size() > 1
		images.append(Image.create_from_data(width, height, has_mips, format, data))
	var array := Texture2DArray.new()
	array.create_from_images(images)
	var path := folder.path_join(category + ".res")
	ResourceSaver.save(array, path)
	print("Lobe: %s: %d layers, %d mips" % [path, layers, mips.size()])
