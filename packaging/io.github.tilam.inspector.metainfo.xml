<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>io.github.tilam.inspector</id>
  <metadata_license>CC0-1.0</metadata_license>
  <name>TILAM Inspector</name>
  <summary>Review 3D localization and mapping sessions of outdoor ground robots</summary>
  <description>
    <p>TILAM localizes a stop-scan-go robot between 3D laser scans from the inclination of the terrain it
    drives on, and merges the scans with ICP into a global map. The inspector shows each scan split into
    ground and non-ground points, the fitted terrain model, the trajectories and the map.</p>
  </description>
  <launchable type="desktop-id">tilam-inspector.desktop</launchable>
  <provides><binary>tilam-inspector</binary><binary>tilam</binary></provides>
</component>
