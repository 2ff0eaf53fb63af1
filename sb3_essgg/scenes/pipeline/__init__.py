"""The scene data pipeline: raw recordings → ``.scene.npz`` (:mod:`.convert`), a live AI2-THOR
builder (:mod:`.build_thor`) and the relation extractor (:mod:`.relations`)."""
