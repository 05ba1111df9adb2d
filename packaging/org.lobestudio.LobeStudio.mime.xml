<?xml version="1.0" encoding="UTF-8"?>
<!-- The project files that `lobe fit` and lobe-studio write (shared-mime-info). -->
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-lobe-project">
    <comment>Lobe Studio project</comment>
    <glob pattern="*.lobe"/>
    <icon name="org.lobestudio.LobeStudio"/>
  </mime-type>
</mime-info>
