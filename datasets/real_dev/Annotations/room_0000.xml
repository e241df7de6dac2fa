<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0000.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>612</width>
    <height>612</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
