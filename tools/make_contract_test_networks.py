#!/usr/bin/python3
"""Writes the small ONNX networks of the graspness model tests: three that break the contract
(tests/engine/graspness/onnx_model_test.cc), one that keeps it with another architecture and a
U-Net of other widths with random weights (unet_runtime_test.cc); each a few KB. Regenerate with
  /usr/bin/python3 tools/make_contract_test_networks.py tests/data/graspness"""
import os
import sys

import torch
import torch.nn as nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_graspness  # noqa: E402  (GraspnessFcn and its export)


class Net(nn.Module):
    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 3, stride=stride, padding=1)

    def forward(self, x):
        return torch.sigmoid(self.conv(x))


CASES = {  # name: (input channels, output channels, stride)
    "three_input_channels": (3, 2, 1),
    "one_output_channel": (5, 1, 1),
    "half_resolution_output": (5, 2, 2),
    "single_convolution": (5, 2, 1),  # keeps the contract; not the U-Net
}


def write_unet(path, widths):
    """GraspnessFcn of `widths` with random weights and BatchNorm statistics, exported as the
    training script exports (BatchNorm and the input scaling folded into the convolutions)."""
    net = train_graspness.GraspnessFcn(widths)
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, nn.BatchNorm2d):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
            elif isinstance(m, nn.ConvTranspose2d) and m.bias is not None:
                m.bias.uniform_(-0.2, 0.2)
    train_graspness.export(net, path, 11)


def main(out_dir):
    torch.manual_seed(0)
    for name, (cin, cout, stride) in CASES.items():
        net = Net(cin, cout, stride).eval()
        torch.onnx.export(net, torch.zeros(1, cin, 16, 16), os.path.join(out_dir, name + ".onnx"),
                          opset_version=11, input_names=["input"], output_names=["graspness"],
                          dynamic_axes={"input": {2: "h", 3: "w"}, "graspness": {2: "h", 3: "w"}})
    write_unet(os.path.join(out_dir, "unet_4_8_12.onnx"), (4, 8, 12))


if __name__ == "__main__":
    main(sys.argv[1])
