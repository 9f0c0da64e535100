"""The process environment fdpetsc sets up: numba's kernel cache follows the sources."""
import os
import shutil
import subprocess
import sys
import textwrap

from fdpetsc import _env


def _package(root, radius_body):
    """A two-module package: ``kernel`` (cached) calls ``field.radius`` of another module."""
    pkg = root / "pkgx"
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "field.py").write_text(textwrap.dedent(f"""
        import numba as nb
        @nb.njit(cache=True)
        def radius(x):
            return {radius_body}
        """))
    if (pkg / "kernel.py").exists():  # only the callee changes
        return pkg
    (pkg / "kernel.py").write_text(textwrap.dedent("""
        import numba as nb
        from pkgx.field import radius
        @nb.njit(cache=True)
        def gap(x):
            return radius(x) - x
        """))
    return pkg


def _gap(root, cache_dir):
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(cache_dir))
    out = subprocess.run([sys.executable, "-c", "from pkgx.kernel import gap; print(gap(1.0))"],
                         capture_output=True, text=True, env=env, check=True)
    return float(out.stdout)


def test_a_changed_callee_module_needs_a_fresh_cache(tmp_path):
    """Why the cache directory is named by the sources' digest: with one fixed directory,
    numba reuses the caller's cached code after only the callee's module changed."""
    pkg = _package(tmp_path, "3.0 * x")
    fixed = tmp_path / "cache"
    assert _gap(tmp_path, fixed) == 2.0
    _package(tmp_path, "5.0 * x")
    assert _gap(tmp_path, fixed) == 2.0  # stale: the old radius
    assert _gap(tmp_path, _env.numba_cache_dir(str(pkg))) == 4.0


def test_the_cache_directory_changes_with_any_source_file(tmp_path):
    pkg = tmp_path / "pkg"
    shutil.copytree(_env.PACKAGE_DIR, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    first = _env.numba_cache_dir(str(pkg))
    assert first == _env.numba_cache_dir(str(pkg))
    assert first.startswith(str(pkg / "__pycache__" / "numba"))
    with open(pkg / "surface" / "motions.py", "a") as f:
        f.write("\n")
    second = _env.numba_cache_dir(str(pkg))
    assert second != first
    (pkg / "surface" / "new_module.py").write_text("")
    assert _env.numba_cache_dir(str(pkg)) not in (first, second)


def test_the_process_uses_the_sources_cache_unless_the_user_set_one(tmp_path):
    code = "import os, fdpetsc; print(os.environ['NUMBA_CACHE_DIR'])"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True)
    assert out.stdout.strip() == _env.numba_cache_dir()
    env["NUMBA_CACHE_DIR"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True)
    assert out.stdout.strip() == str(tmp_path)
