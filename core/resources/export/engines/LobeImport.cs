// Unity editor script of a Lobe Studio export (README.md of the export, "Unity"):
// builds one Texture2DArray asset per parameter category with the fitted mips.
// Select the export folder (the one holding manifest.json) in the Project window,
// then Lobe > Build Texture2DArrays. For every unity/<category>_mip<m>.exr it sets
// the import settings the values need (signed half floats: linear, uncompressed,
// readable, no mips, no resizing), then copies each layer of each mip's atlas into
// the array: layer L is the L-th block of rows from the top of the atlas. Where the
// export has section 6.3's coordinate map S (unity/synthesis.exr, finest level only),
// it imports S as a Texture2D the shader reads exactly: float, Point, no mips.
using System.IO;
using UnityEditor;
using UnityEngine;

public static class LobeImport
{
    [System.Serializable]
    public class Mip { public int mip; public int width; public int height; }

    [System.Serializable]
    public class Manifest { public string precision; public Mip[] mips; }

    static readonly string[] Categories = { "coefficients", "centres", "alphas" };

    [MenuItem("Lobe/Build Texture2DArrays")]
    static void Build()
    {
        string folder = AssetDatabase.GetAssetPath(Selection.activeObject);
        string manifestPath = Path.Combine(folder, "manifest.json");
        if (!File.Exists(manifestPath))
        {
            EditorUtility.DisplayDialog("Lobe", "Select the export folder (with manifest.json).", "OK");
            return;
        }
        Manifest manifest = JsonUtility.FromJson<Manifest>(File.ReadAllText(manifestPath));
        bool half = manifest.precision != "float";
        foreach (string category in Categories)
        {
            string first = Path.Combine(folder, "unity", category + "_mip0.exr");
            if (!File.Exists(first)) continue;  // a category the export left out
            BuildArray(folder, category, manifest, half);
        }
        string synthesis = Path.Combine(folder, "unity", "synthesis.exr");
        if (File.Exists(synthesis))
            Debug.Log("Lobe: " + synthesis + ": " + ImportLinear(synthesis, false, FilterMode.Point).width
                      + " texels wide");
        AssetDatabase.SaveAssets();
    }

    // A linear, uncompressed texture without mips, as the file holds it.
    static Texture2D ImportLinear(string path, bool half, FilterMode filter)
    {
        TextureImporter importer = (TextureImporter)AssetImporter.GetAtPath(path);
        importer.textureType = TextureImporterType.Default;
        importer.textureShape = TextureImporterShape.Texture2D;
        importer.sRGBTexture = false;           // linear data
        importer.alphaIsTransparency = false;   // alpha holds parameters
        importer.npotScale = TextureImporterNPOTScale.None;
        importer.isReadable = true;             // GetPixels below
        importer.mipmapEnabled = false;         // the fitted mips are the other files
        importer.maxTextureSize = 16384;
        importer.filterMode = filter;
        importer.wrapMode = TextureWrapMode.Repeat;
        importer.textureCompression = TextureImporterCompression.Uncompressed;
        TextureImporterPlatformSettings settings = importer.GetDefaultPlatformTextureSettings();
        settings.format = half ? TextureImporterFormat.RGBAHalf : TextureImporterFormat.RGBAFloat;
        settings.maxTextureSize = 16384;
        settings.textureCompression = TextureImporterCompression.Uncompressed;
        importer.SetPlatformTextureSettings(settings);
        importer.SaveAndReimport();
        return AssetDatabase.LoadAssetAtPath<Texture2D>(path);
    }

    static void BuildArray(string folder, string category, Manifest manifest, bool half)
    {
        Mip finest = manifest.mips[0];
        Texture2D atlas0 = ImportLinear(Path.Combine(folder, "unity", category + "_mip0.exr"), half,
                                         FilterMode.Bilinear);
        int layers = atlas0.height / finest.height;
        Texture2DArray array = new Texture2DArray(finest.width, finest.height, layers,
            half ? TextureFormat.RGBAHalf : TextureFormat.RGBAFloat, manifest.mips.Length, true);
        array.filterMode = FilterMode.Trilinear;
        array.wrapMode = TextureWrapMode.Repeat;
        for (int m = 0; m < manifest.mips.Length; ++m)
        {
            Mip mip = manifest.mips[m];
            Texture2D atlas = m == 0 ? atlas0
                : ImportLinear(Path.Combine(folder, "unity", category + "_mip" + m + ".exr"), half,
                               FilterMode.Bilinear);
            Color[] pixels = atlas.GetPixels(0);  // rows from the bottom of the image
            for (int layer = 0; layer < layers; ++layer)
            {
                // Layer L is rows [L h, (L + 1) h) from the top: from the bottom it starts at
                // (layers - 1 - L) h. Unity's rows of a layer run bottom-up, as the array's do.
                Color[] block = new Color[mip.width * mip.height];
                int row0 = (layers - 1 - layer) * mip.height;
                for (int y = 0; y < mip.height; ++y)
                    System.Array.Copy(pixels, (row0 + y) * mip.width, block, y * mip.width, mip.width);
                array.SetPixels(block, layer, m);
            }
        }
        array.Apply(false, false);  // keep the fitted mips: no regeneration
        string asset = Path.Combine(folder, "unity", category + ".asset");
        AssetDatabase.CreateAsset(array, asset);
        Debug.Log("Lobe: " + asset + ": " + layers + " layers, " + manifest.mips.Length + " mips");
    }
}
