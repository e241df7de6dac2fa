<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0035.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>500</width>
    <height>375</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
