"""Features extractors and graph encoders for ``ESSGG-v0`` observations."""

from sb3_essgg.features.extractor import VISION_MODES, ESSGGExtractor
from sb3_essgg.features.graph_encoder import GraphEncoder
from sb3_essgg.features.hgt import FastHGTConv
from sb3_essgg.features.map_encoder import MapEncoder

__all__ = ["VISION_MODES", "ESSGGExtractor", "FastHGTConv", "GraphEncoder", "MapEncoder"]
