"""Detection: the detector network and its weights (detector.py, pretrained.py), the engines it
runs on (backends.py: PyTorch or onnxruntime), its training (train.py, engine.py, presets.py),
its evaluation (metrics.py, evaluate.py on rendered test splits, photo_bench.py on any VOC
folder), its export for a Jetson (export.py), `spotgrasp detect` (detect.py) and the oracle
boxes read off segmentation masks (oracle.py)."""
