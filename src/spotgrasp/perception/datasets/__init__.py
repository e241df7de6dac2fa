"""Datasets: the PASCAL VOC layout the detectors read (data.py, voc_dataset.py), the synthetic
renderer that drives the simulator (synth.py, synth_scene.py; synth_looks.py for furs, floors,
lights and sensor effects), renders on real photographs (composite.py), real bears pasted onto
photos (paste.py), and real photographs gathered, filtered against the reserved ones and
restored from their sources (photos.py, photo_restore.py)."""
