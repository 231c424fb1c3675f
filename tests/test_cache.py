"""The content-hash stage cache: keys, hits, bit-identical reuse, corruption, CLI."""
from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from repro.store.cache import CacheEntry, StageCache, code_version
from repro.run.experiment import TIMING_METRICS
from repro.run.pipeline import run_pipeline

from conftest import SMALL, compose


def _run(cfg, tmp_path, name, cache):
    return run_pipeline(cfg, tmp_path / name, cache=cache)


def _same_results(a: dict, b: dict) -> None:
    for k, v in a["metrics"].items():
        if k not in TIMING_METRICS:
            assert b["metrics"][k] == v, k
    for k in ("mapping", "confusion", "per_class", "table2", "em_trace", "predictions", "dataset_sha256", "lopo",
              "reviewer_notes", "run_key"):
        assert a[k] == b[k], k


def test_cached_rerun_is_bit_identical_and_hits_every_stage(tmp_path):
    cfg = compose("run", SMALL)
    cold = _run(cfg, tmp_path, "cold", None)
    cache = StageCache(tmp_path / "cache")
    first = _run(cfg, tmp_path, "first", cache)
    assert not any(s["hit"] for s in first["cache"].values())
    second = _run(cfg, tmp_path, "second", StageCache(tmp_path / "cache"))
    assert {k: v["hit"] for k, v in second["cache"].items()} == {
        "data": True, "features": True, "model": True, "evaluation": True, "notes": True}
    _same_results(cold, first)
    _same_results(cold, second)
    for name in ("features.csv", "model.json", "em_trace.csv", "config.yaml", "silhouette_samples.csv"):
        assert (tmp_path / "cold" / name).read_bytes() == (tmp_path / "second" / name).read_bytes(), name
    # claims.md too, but for the rows of claims on a wall-clock metric (measured anew by each cold run)
    timed = [f"`{c['id']}`" for c in cold["claims"] if c.get("metric") in TIMING_METRICS]
    assert timed, "no claim on a timing metric: the exclusion below is dead"

    def untimed(name: str) -> list[str]:
        lines = (tmp_path / name / "claims.md").read_text().splitlines()
        return [line for line in lines if not any(t in line for t in timed)]

    assert untimed("cold") == untimed("second")


def test_voting_ablation_reuses_data_features_and_model(tmp_path):
    cache_dir = tmp_path / "cache"
    _run(compose("run", SMALL + ["voting=majority"]), tmp_path, "a", StageCache(cache_dir))
    res = _run(compose("run", SMALL + ["voting=sum_log_prob"]), tmp_path, "b", StageCache(cache_dir))
    hits = {k: v["hit"] for k, v in res["cache"].items()}
    assert hits == {"data": True, "features": True, "model": True, "evaluation": False, "notes": False}
    fresh = _run(compose("run", SMALL + ["voting=sum_log_prob"]), tmp_path, "c", None)
    _same_results(fresh, res)


def test_keys_follow_config_inputs_and_code(tmp_path):
    c = StageCache(tmp_path)
    k = c.key("data", {"seed": 0}, code="v1")
    assert k == c.key("data", {"seed": 0}, code="v1")
    assert k != c.key("data", {"seed": 1}, code="v1")
    assert c.key("features", {"kind": "variance"}, {"data": "a"}, code="v1") != c.key(
        "features", {"kind": "variance"}, {"data": "b"}, code="v1")
    # another code version (tests/test_cache_keys.py: what an edit does to it) is another key;
    # none given: the whole package's
    assert c.key("data", {"seed": 0}, code="v2") != k
    assert c.key("data", {"seed": 0}) == c.key("data", {"seed": 0}, code=code_version()) != k
    with pytest.raises(ValueError, match="unknown stage"):
        c.key("nope", {}, code="v1")


def test_seed_change_misses_data(tmp_path):
    cache_dir = tmp_path / "cache"
    _run(compose("run", SMALL + ["seed=0"]), tmp_path, "a", StageCache(cache_dir))
    res = _run(compose("run", SMALL + ["seed=1"]), tmp_path, "b", StageCache(cache_dir))
    assert not res["cache"]["data"]["hit"]


@pytest.mark.parametrize("damage", ["truncate", "flip", "delete"])
def test_corrupt_entry_is_detected_removed_and_rebuilt(tmp_path, caplog, damage):
    cfg = compose("run", SMALL)
    cache_dir = tmp_path / "cache"
    ref = _run(cfg, tmp_path, "ref", StageCache(cache_dir))
    entry = StageCache(cache_dir).path("data", ref["cache"]["data"]["key"])
    target = entry / "landmarks.npy"
    raw = target.read_bytes()
    if damage == "truncate":
        target.write_bytes(raw[: len(raw) // 2])
    elif damage == "flip":
        target.write_bytes(raw[:-9] + bytes([raw[-9] ^ 0xFF]) + raw[-8:])
    else:
        target.unlink()
    with caplog.at_level(logging.WARNING, logger="repro.store.cache"):
        res = _run(cfg, tmp_path, "again", StageCache(cache_dir))
    assert "corrupt" in caplog.text
    assert not res["cache"]["data"]["hit"]
    assert res["cache"]["features"]["hit"]  # downstream entries keyed by the same data key stay valid
    _same_results(ref, res)
    # the rebuilt entry is whole again
    assert StageCache(cache_dir).load("data", ref["cache"]["data"]["key"]) is not None


def test_disabled_cache_writes_nothing(tmp_path):
    cfg = compose("run", SMALL + ["cache.enabled=false"])
    c = StageCache(tmp_path / "cache", enabled=cfg.cache.enabled)
    res = _run(cfg, tmp_path, "a", c)
    assert not (tmp_path / "cache").exists()
    assert not any(s["hit"] for s in res["cache"].values())


def test_store_is_atomic_and_tolerates_a_concurrent_writer(tmp_path):
    c = StageCache(tmp_path)
    entry = CacheEntry(arrays={"x": np.arange(5.0)}, data={"a": 1})
    c.store("model", "k" * 64, entry)
    c.store("model", "k" * 64, CacheEntry(arrays={"x": np.zeros(5)}, data={"a": 2}))  # loser keeps first copy
    got = c.load("model", "k" * 64)
    assert got.data == {"a": 1} and np.array_equal(got.arrays["x"], np.arange(5.0))
    assert not list(tmp_path.glob("model/*/.tmp-*"))
    # a directory without manifest (a writer killed before its rename cannot produce one, but
    # a hand-made or half-deleted entry can) is never read
    bad = c.path("model", "b" * 64)
    bad.mkdir(parents=True)
    (bad / "x.npy").write_bytes(b"junk")
    assert c.load("model", "b" * 64) is None
    c.store("model", "b" * 64, entry)
    assert c.load("model", "b" * 64).data == {"a": 1}


def test_no_pickle(tmp_path):
    c = StageCache(tmp_path)
    with pytest.raises(TypeError, match="pickle"):
        c.store("data", "o" * 64, CacheEntry(arrays={"x": np.array([{"a": 1}], dtype=object)}))
    # entries are plain .npy/.parquet/.json files
    res = _run(compose("run", SMALL), tmp_path, "run", StageCache(tmp_path / "cache"))
    suffixes = {p.suffix for p in (tmp_path / "cache").rglob("*") if p.is_file()}
    assert suffixes <= {".npy", ".parquet", ".json"}, suffixes
    manifest = json.loads((StageCache(tmp_path / "cache").path("data", res["cache"]["data"]["key"]) / "manifest.json").read_text())
    assert set(manifest["files"]) == {"landmarks.npy", "meta.parquet", "data.json"}


def test_cache_cli_info_and_clear(tmp_path, capsys):
    from repro.app.cli import main

    _run(compose("run", SMALL), tmp_path, "run", StageCache(tmp_path / "cache"))
    (tmp_path / "cache" / "data" / "ab").mkdir(parents=True, exist_ok=True)
    (tmp_path / "cache" / "data" / "ab" / ".tmp-999999999-deadbeef").mkdir()  # a killed writer's leftover
    assert main(["cache", "info", "--dir", str(tmp_path / "cache")]) == 0
    out = capsys.readouterr().out
    assert "6 entries" in out and "evaluation" in out and "notes" in out and "1 temporary dir" in out
    assert main(["cache", "clear", "model", "--dir", str(tmp_path / "cache")]) == 0
    assert "removed 1 entry" in capsys.readouterr().out
    info = StageCache(tmp_path / "cache").info()
    assert info["stages"]["model"]["entries"] == 0 and info["stages"]["data"]["entries"] == 1
    assert main(["cache", "clear", "--dir", str(tmp_path / "cache")]) == 0
    assert "removed 5 entries" in capsys.readouterr().out
    info = StageCache(tmp_path / "cache").info()
    assert info["entries"] == 0 and info["stale_temp"] == 0


def test_landmark_file_content_is_part_of_the_key(tmp_path):
    from repro.config import GenerateConfig
    from repro.data.load import write_generated

    gen = compose("generate", [o for o in SMALL if o.startswith("data.")] + ["output.table_format=csv"])
    assert isinstance(gen, GenerateConfig)
    manifest = write_generated(gen, tmp_path / "gen")
    table = tmp_path / "gen" / manifest["table"]
    overrides = ["data=landmarks", f"data.path={table}", "data.min_valid_frames=20", "metrics.timing_repeats=1"]
    cache_dir = tmp_path / "cache"
    a = _run(compose("run", overrides), tmp_path, "a", StageCache(cache_dir))
    b = _run(compose("run", overrides), tmp_path, "b", StageCache(cache_dir))
    assert b["cache"]["data"]["hit"]
    # same path, different content: a new key
    text = table.read_text().splitlines()
    header, rows = text[0], text[1:]
    cols = header.split(",")
    ix = cols.index("x")
    first = rows[0].split(",")
    first[ix] = repr(float(first[ix]) + 0.001)
    table.write_text("\n".join([header, ",".join(first)] + rows[1:]) + "\n")
    c = _run(compose("run", overrides), tmp_path, "c", StageCache(cache_dir))
    assert not c["cache"]["data"]["hit"]
    assert c["dataset_sha256"] != a["dataset_sha256"]


def test_clear_and_info_see_only_the_caches_own_entries(tmp_path, caplog):
    """Issue 11, defect 1: what decides deletion is an entry's manifest, not a folder's name."""
    from repro.store.cache import CacheEntry

    cache = StageCache(tmp_path)
    key = cache.key("features", {"a": 1}, code="v1")
    cache.store("features", key, CacheEntry(data={"x": 1}))
    lookalikes = [
        tmp_path / "features" / key[:2] / ("0" * 64),  # right shape, no manifest
        tmp_path / "features" / "zz" / key,  # not a shard name
        tmp_path / "model" / key[:2] / key,  # a manifest naming another stage
        tmp_path / "data" / "raw" / ".tmp-999999999-deadbeef",  # a temp name outside a shard
    ]
    for d in lookalikes:
        d.mkdir(parents=True)
    (tmp_path / "model" / key[:2] / key / "manifest.json").write_text(json.dumps({"stage": "features", "key": key}))
    (tmp_path / "features" / "zz" / key / "manifest.json").write_text(json.dumps({"stage": "features", "key": key}))
    (tmp_path / "notes.txt").write_text("mine")

    info = cache.info()
    assert info["entries"] == 1 and info["stale_temp"] == 0
    with caplog.at_level("WARNING", logger="repro.store.cache"):
        assert cache.clear() == 1
    assert not cache.path("features", key).exists()
    assert all(d.is_dir() for d in lookalikes) and (tmp_path / "notes.txt").is_file()
    assert cache.clean_stale() == 0 and lookalikes[-1].is_dir()
    kept = {str(p.relative_to(tmp_path)) for p in cache.foreign()}
    assert kept == {"notes.txt", "data/raw", "features/zz", f"features/{key[:2]}/{'0' * 64}",
                    f"model/{key[:2]}/{key}"}
    assert "kept 5 item(s)" in caplog.text and "notes.txt" in caplog.text


def _entry_of(cache: StageCache, stage: str, n: int, size: int) -> str:
    key = cache.key(stage, {"n": n}, code="v1")
    cache.store(stage, key, CacheEntry(arrays={"a": np.zeros(size, dtype=np.uint8)}))
    return key


def test_prune_removes_least_recently_used_first_and_only_entries(tmp_path):
    """Used = stored or last hit (the entry directory's mtime, touched by load)."""
    import os

    from repro.store.cache import parse_size

    cache = StageCache(tmp_path)
    keys = [_entry_of(cache, "features", n, 100_000) for n in range(4)]
    for age, key in zip((400, 300, 200, 100), keys):  # stored in order: keys[0] the oldest
        os.utime(cache.path("features", key), (1e9 - age, 1e9 - age))
    assert cache.load("features", keys[0]) is not None  # a hit makes the oldest the newest
    lookalike = tmp_path / "features" / keys[1][:2] / ("0" * 64)
    lookalike.mkdir(parents=True)
    (lookalike / "big.npy").write_bytes(b"x" * 500_000)  # not the cache's: never counted or removed
    (tmp_path / "notes.txt").write_text("mine")
    one = sum(e["bytes"] for e in cache.entries()) // 4
    done = cache.prune(2 * one)
    assert done["removed"] == 2 and done["kept"] == 2 and done["kept_bytes"] == 2 * one
    left = {e["path"].name for e in cache.entries()}
    assert left == {keys[0], keys[3]}  # keys[1], keys[2]: least recently used
    assert lookalike.is_dir() and (tmp_path / "notes.txt").is_file()
    assert cache.prune(10 * one)["removed"] == 0
    assert parse_size("2G") == 2 * 10**9 and parse_size("500M") == 5 * 10**8 and parse_size("1GiB") == 2**30
    assert parse_size("2048") == 2048
    with pytest.raises(ValueError, match="not a size"):
        parse_size("2X")


def test_cache_cli_prune_and_size_warning(tmp_path, capsys, monkeypatch):
    from repro.store import cache_upkeep
    from repro.app.cli import main

    cache = StageCache(tmp_path)
    for n in range(3):
        _entry_of(cache, "model", n, 1_000_000)
    assert cache.size_warning() is None  # 3 MB: below the 5 GB default
    monkeypatch.setattr(cache_upkeep, "WARN_BYTES", 2_000_000)  # where size_warning reads it
    assert "repro cache prune" in cache.size_warning()
    assert main(["cache", "info", "--dir", str(tmp_path)]) == 0
    assert "repro cache prune" in capsys.readouterr().out
    assert main(["cache", "prune", "--max-size", "1.5M", "--dir", str(tmp_path)]) == 0
    assert "removed 2 entries" in capsys.readouterr().out
    assert len(cache.entries()) == 1
    assert main(["cache", "prune", "--max-size", "lots", "--dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--max-size" in err
    assert main(["cache", "prune", "--dir", str(tmp_path)]) == 2
    assert len(cache.entries()) == 1
