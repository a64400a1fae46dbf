"""Cluster-launcher YAMLs pass Ray's own offline validation and declare the placement resources."""

from pathlib import Path

import pytest
import yaml
from ray.autoscaler._private.util import prepare_config, validate_config

CLUSTER = Path(__file__).resolve().parent.parent / "configs" / "cluster"


@pytest.mark.parametrize("name", ["onprem.yaml", "aws.yaml"])
def test_cluster_yaml_validates(name):
    config = prepare_config(yaml.safe_load((CLUSTER / name).read_text()))
    validate_config(config)
    text = (CLUSTER / name).read_text()
    for resource in ("simulator", "policy", "masker"):
        assert f'"{resource}"' in text, f"{name} never declares the '{resource}' resource"


def test_a_broken_cluster_yaml_is_rejected():
    config = yaml.safe_load((CLUSTER / "aws.yaml").read_text())
    config["available_node_types"]["sim_cpu"]["max_workers"] = "many"
    with pytest.raises(Exception, match="many"):
        validate_config(prepare_config(config))
