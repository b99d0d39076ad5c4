#!/usr/bin/python3
"""Writes the small ONNX networks that break the graspness model contract, for
tests/engine/graspness/onnx_model_test.cc (each a few hundred bytes; regenerate with
  /usr/bin/python3 tools/make_contract_test_networks.py tests/data/graspness)."""
import os
import sys

import torch
import torch.nn as nn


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
}


def main(out_dir):
    torch.manual_seed(0)
    for name, (cin, cout, stride) in CASES.items():
        net = Net(cin, cout, stride).eval()
        torch.onnx.export(net, torch.zeros(1, cin, 16, 16), os.path.join(out_dir, name + ".onnx"),
                          opset_version=11, input_names=["input"], output_names=["graspness"],
                          dynamic_axes={"input": {2: "h", 3: "w"}, "graspness": {2: "h", 3: "w"}})


if __name__ == "__main__":
    main(sys.argv[1])
