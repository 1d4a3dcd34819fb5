"""MotionScribe: text to 2D COCO-18 motion. Training, evaluation and ONNX export."""
