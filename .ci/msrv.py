"""The crate's declared minimum Rust (Cargo.toml's rust-version) is the true one.

1. No package the crate builds with, for any feature set (dev-dependencies included: the tests
   must build too), declares a newer rust-version than the crate's (from `cargo metadata` of
   the locked graph).
2. The crate uses no std API newer than that (clippy's `incompatible_msrv` lint, which reads
   rust-version, on the library with every feature).
3. The crate itself builds with that toolchain where the machine has it (`rustup toolchain
   list`): `cargo +MSRV check` without default features and with all of them; otherwise it says
   it skipped that step.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys


def version(text: str) -> tuple[int, ...]:
    parts = [int(x) for x in text.split(".")]
    return tuple(parts + [0] * (3 - len(parts)))


def main() -> int:
    meta = json.loads(subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--locked", "--all-features"],
        check=True, capture_output=True, text=True).stdout)
    packages = {p["id"]: p for p in meta["packages"]}
    root = packages[meta["resolve"]["root"]]
    msrv = root["rust_version"]
    if not msrv:
        print("msrv: Cargo.toml declares no rust-version", file=sys.stderr)
        return 1
    newer = sorted((p["name"], p["version"], p["rust_version"]) for p in packages.values()
                   if p["rust_version"] and version(p["rust_version"]) > version(msrv))
    if newer:
        for name, v, rv in newer:
            print(f"msrv: {name} {v} needs Rust {rv}, newer than rust-version = {msrv}", file=sys.stderr)
        return 1
    print(f"msrv: rust-version = {msrv}; no dependency needs a newer Rust "
          f"({len(packages) - 1} packages)")
    lint = ["cargo", "clippy", "--locked", "--lib", "--all-features", "--",
            "-A", "clippy::all", "-D", "clippy::incompatible_msrv"]
    print("msrv:", " ".join(lint), flush=True)
    if subprocess.run(lint).returncode:
        return 1
    short = ".".join(msrv.split(".")[:2])
    toolchains = subprocess.run(["rustup", "toolchain", "list"], capture_output=True, text=True).stdout
    have = next((t.split()[0] for t in toolchains.splitlines() if t.startswith((msrv + "-", short + "-"))), None)
    if have is None:
        print(f"msrv: no {msrv} toolchain on this machine; skipped building with it")
        return 0
    for features in (["--lib", "--no-default-features"], ["--lib", "--all-features"]):
        cmd = ["cargo", f"+{have.split('-')[0]}", "check", "--locked", *features]
        print("msrv:", " ".join(cmd), flush=True)
        if subprocess.run(cmd, env={**os.environ, "CARGO_TARGET_DIR": "target/msrv"}).returncode:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
