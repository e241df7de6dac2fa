<annotation>
  <folder>JPEGImages</folder>
  <filename>0500_00001_2.jpg</filename>
  <source>spotgrasp synthetic, camera wrist</source>
  <size>
    <width>512</width>
    <height>288</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
