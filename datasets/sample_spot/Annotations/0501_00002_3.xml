<annotation>
  <folder>JPEGImages</folder>
  <filename>0501_00002_3.jpg</filename>
  <source>spotgrasp synthetic, camera spot_right</source>
  <size>
    <width>480</width>
    <height>640</height>
    <depth>1</depth>
  </size>
  <segmented>1</segmented>
</annotation>
