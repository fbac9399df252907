"""The built documentation site (mkdocs build --strict into a scratch folder): it builds without
a warning, every link and anchor resolves, lists render as lists, the API reference is complete
and shows no raw Sphinx role, the model's equations and figures are there."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tools.check_site import check_readme, check_site
from tools.griffe_roles import documented_modules

ROOT = Path(__file__).parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    mkdocs = shutil.which("mkdocs", path=str(Path(sys.executable).parent)) or shutil.which("mkdocs")
    if mkdocs is None:
        pytest.skip("mkdocs is not installed (pip install -e '.[docs]')")
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run(
        [mkdocs, "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    assert "WARNING" not in done.stderr, done.stderr[-4000:]
    return out


def html(site, page):
    return (site / page / "index.html" if page else site / "index.html").read_text()


def test_links_anchors_lists_and_roles(site):
    assert check_site(site) == []
    assert check_readme(site) == []


def test_nested_lists_nest(site):
    # the cascade's three loops are an ordered list whose items hold bullet lists
    page = html(site, "baselines")
    assert re.search(r"<ol>\s*<li>.*?<ul>\s*<li>", page, flags=re.S)
    # the experiment log's findings, once a flat '- ' paragraph, are a list
    assert "<li>The residual does not even match its base" in html(site, "experiment-log")


def test_every_public_module_is_on_an_api_page(site):
    documented = documented_modules(str(ROOT / "docs" / "api" / "*.md"))
    modules = set()
    for path in (ROOT / "pneumatic_gym").rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__main__" or any(p.startswith("_") and p != "__init__" for p in parts):
            continue
        modules.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    assert modules - documented == set()
    envs = html(site, "api/envs")
    assert 'id="pneumatic_gym.envs.sb3.SB3VecEnv"' in envs
    for module in ("pneumatic_gym.identify", "pneumatic_gym.physics.tube", "pneumatic_gym.envs.render"):
        assert f'id="{module}"' in "".join(p.read_text() for p in (site / "api").rglob("*.html"))


def test_roles_became_links(site):
    physics = html(site, "api/physics")
    # ':func:`lugre_slope`' in the friction module's docstring
    assert re.search(
        r'<a class="autorefs autorefs-internal"[^>]*href="#pneumatic_gym.physics.friction.lugre_slope"', physics
    )
    # ':class:`~pneumatic_gym.ActuatorParams`' (a re-export) links to the class on another page
    identify = html(site, "api/identify")
    assert 'href="../simulator/#pneumatic_gym.params.ActuatorParams"' in identify


def test_model_page_has_equations_and_the_diagram(site):
    model = html(site, "model")
    assert model.count('class="arithmatex"') > 40
    assert r"\sigma_0 z + \sigma_1 \dot z" in model and "b_{cr}" in model
    assert 'src="../figures/actuator.svg"' in model
    assert "mathjax" in model.lower()


def test_paper_figures_are_images(site):
    paper = html(site, "paper")
    for fig in ("paper_fig_ad", "paper_fig_eh", "paper_fig_il"):
        assert re.search(rf'<img[^>]+src="../figures/{fig}.png"', paper)
