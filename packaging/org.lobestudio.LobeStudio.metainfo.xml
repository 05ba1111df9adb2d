<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>org.lobestudio.LobeStudio</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>LicenseRef-proprietary</project_license>
  <name>Lobe Studio</name>
  <summary>Fit measured BTF materials and export them for real-time engines</summary>
  <description>
    <p>
      Lobe Studio turns a bidirectional texture function (tens of thousands of
      photographs of one material sample under every light and view direction)
      into a compact model that an engine renders in real time. Every texel's
      apparent BRDF is fitted with a sum of products of spherical Gaussians,
      with optimized parameterization and hierarchical fitting.
    </p>
    <ul>
      <li>Load Bonn UBO2003, UTIA and UBO2014 BTF data and inspect raw, fitted and difference slices of any texel</li>
      <li>Tune the lobe count, the variate count and the smoothness weights while the fit's error against time is drawn live</li>
      <li>Edit single lobes by hand, with undo, and refit from the edited state</li>
      <li>Preview the material on a plane, a sphere and cloth through an OpenGL 4.3 renderer</li>
      <li>Export parameter textures and shader code for engines, leaving out what a scene does not need</li>
    </ul>
    <p>The lobe command-line tool runs the same fits and exports in batch.</p>
  </description>
  <launchable type="desktop-id">org.lobestudio.LobeStudio.desktop</launchable>
  <provides>
    <binary>lobe-studio</binary>
    <binary>lobe</binary>
  </provides>
  <categories>
    <category>Graphics</category>
    <category>3DGraphics</category>
  </categories>
  <content_rating type="oars-1.1"/>
  <releases>
    <release version="0.1.0" date="2026-12-12"/>
  </releases>
</component>
