// The UnityEngine and UnityEditor names the export's LobeImport.cs uses, with their
// signatures as Unity's scripting reference gives them, so that mono's C# compiler
// (mcs) checks the script here. Bodies are empty: nothing of this runs.
namespace UnityEngine
{
    public class Object { }
    public struct Color { public float r, g, b, a; }
    public enum TextureFormat { RGBAHalf = 17, RGBAFloat = 20 }
    public enum FilterMode { Point, Bilinear, Trilinear }
    public enum TextureWrapMode { Repeat, Clamp, Mirror, MirrorOnce }
    public class Texture : Object
    {
        public FilterMode filterMode { get; set; }
        public TextureWrapMode wrapMode { get; set; }
        public virtual int width { get { return 0; } set { } }
        public virtual int height { get { return 0; } set { } }
    }
    public class Texture2D : Texture
    {
        public Color[] GetPixels(int miplevel) { return null; }
    }
    public class Texture2DArray : Texture
    {
        public Texture2DArray(int width, int height, int depth, TextureFormat textureFormat,
                              int mipCount, bool linear) { }
        public void SetPixels(Color[] colors, int arrayElement, int miplevel) { }
        public void Apply(bool updateMipmaps, bool makeNoLongerReadable) { }
    }
    public static class JsonUtility
    {
        public static T FromJson<T>(string json) { return default(T); }
    }
    public static class Debug
    {
        public static void Log(object message) { }
    }
}

namespace UnityEditor
{
    using UnityEngine;

    [System.AttributeUsage(System.AttributeTargets.Method)]
    public sealed class MenuItem : System.Attribute
    {
        public MenuItem(string itemName) { }
    }
    public static class Selection
    {
        public static Object activeObject { get { return null; } set { } }
    }
    public static class AssetDatabase
    {
        public static string GetAssetPath(Object assetObject) { return ""; }
        public static T LoadAssetAtPath<T>(string assetPath) where T : Object { return null; }
        public static void CreateAsset(Object asset, string path) { }
        public static void SaveAssets() { }
    }
    public static class EditorUtility
    {
        public static bool DisplayDialog(string title, string message, string ok) { return true; }
    }
    public enum TextureImporterType { Default = 0 }
    public enum TextureImporterShape { Texture2D = 1, Texture2DArray = 4 }
    public enum TextureImporterNPOTScale { None = 0 }
    public enum TextureImporterCompression { Uncompressed = 0 }
    public enum TextureImporterFormat { RGBAHalf = 17, RGBAFloat = 20 }
    public class TextureImporterPlatformSettings
    {
        public TextureImporterFormat format { get; set; }
        public int maxTextureSize { get; set; }
        public TextureImporterCompression textureCompression { get; set; }
    }
    public class AssetImporter : Object
    {
        public static AssetImporter GetAtPath(string path) { return null; }
        public void SaveAndReimport() { }
    }
    public class TextureImporter : AssetImporter
    {
        public TextureImporterType textureType { get; set; }
        public TextureImporterShape textureShape { get; set; }
        public bool sRGBTexture { get; set; }
        public bool alphaIsTransparency { get; set; }
        public TextureImporterNPOTScale npotScale { get; set; }
        public bool isReadable { get; set; }
        public bool mipmapEnabled { get; set; }
        public int maxTextureSize { get; set; }
        public FilterMode filterMode { get; set; }
        public TextureWrapMode wrapMode { get; set; }
        public TextureImporterCompression textureCompression { get; set; }
        public TextureImporterPlatformSettings GetDefaultPlatformTextureSettings() { return null; }
        public void SetPlatformTextureSettings(TextureImporterPlatformSettings platformSettings) { }
    }
}
