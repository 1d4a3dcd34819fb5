"""The speed benchmark's native side (issue 20): FLOPs per request from the ONNX graphs, the graphs and the
contract sampler through native ONNX Runtime and the torch modules, and the MatMul rate of this host.
`npm run bench:browser` runs `python -m motionscribe.bench.native` first, then the browser suite."""
