"""Workspace-level checks: package manifests, catkin_lint, the C++ and Python style, and the
setup script's refusals."""
import fcntl
import glob
import os
import pathlib
import subprocess
import tempfile
import xml.etree.ElementTree as ET

import pytest
import yaml

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SETUP = os.path.join(WORKSPACE, "catkin_ws_setup.sh")
PACKAGES = sorted(glob.glob(os.path.join(WORKSPACE, "src", "*", "package.xml")))
ENV = dict(os.environ, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""))


def test_spec_layout_packages_exist():
    names = sorted(os.path.basename(os.path.dirname(path)) for path in PACKAGES)
    assert names == ["cotracker_ros", "pruning_description", "pruning_eval", "pruning_msgs",
                     "pruning_sim", "pruning_visp_servo"]
    for directory in ("launch", "tests"):
        assert os.path.isdir(os.path.join(WORKSPACE, directory)), directory


@pytest.mark.parametrize("manifest", PACKAGES, ids=lambda p: os.path.basename(os.path.dirname(p)))
def test_package_xml_is_format_3_and_named_like_its_folder(manifest):
    root = ET.parse(manifest).getroot()
    assert root.get("format") == "3"
    assert root.findtext("name") == os.path.basename(os.path.dirname(manifest))
    assert root.findtext("license")


def test_catkin_lint_reports_no_errors_or_warnings():
    result = subprocess.run(["catkin_lint", "-W2", "--strict", "src"], cwd=WORKSPACE, env=ENV,
                            capture_output=True, text=True)
    problems = [line for line in result.stdout.splitlines()
                if ": error:" in line or ": warning:" in line]
    assert problems == [], "\n".join(problems)
    assert result.returncode == 0, result.stdout + result.stderr


def tracked_files(*patterns):
    result = subprocess.run(["git", "ls-files", *patterns], cwd=WORKSPACE, env=ENV,
                            capture_output=True, text=True, check=True)
    return result.stdout.split()


def python_programs():
    """Every tracked Python file: *.py and the extension-less nodes and scripts whose first
    line names python."""
    files = tracked_files("*.py")
    for path in tracked_files("src/*/nodes/*", "src/*/scripts/*"):
        with open(os.path.join(WORKSPACE, path), "rb") as stream:
            if not path.endswith(".py") and b"python" in stream.readline():
                files.append(path)
    return sorted(files)


def test_cpp_follows_the_clang_format_style():
    """.clang-format (Google, 100 columns) on every C++ file: clang-format changes nothing."""
    files = tracked_files("*.cpp", "*.h")
    assert len(files) > 40
    result = subprocess.run(["clang-format", "--style=file", "--dry-run", "--Werror", *files],
                            cwd=WORKSPACE, env=ENV, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]


def test_python_is_flake8_clean():
    """.flake8 (100 columns) on every Python file, nodes and scripts included."""
    files = python_programs()
    assert len(files) > 40
    result = subprocess.run(["/usr/bin/python3", "-m", "flake8", *files], cwd=WORKSPACE, env=ENV,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-1000:]


def test_header_guards_are_the_path_in_one_style():
    """#ifndef PACKAGE_FILE_H_ (Google style: the trailing underscore), #endif  // the same."""
    for path in tracked_files("*.h"):
        name = os.path.basename(path)[:-2].upper()
        with open(os.path.join(WORKSPACE, path)) as stream:
            text = stream.read()
        guard = next(line.split()[1] for line in text.splitlines() if line.startswith("#ifndef"))
        assert guard.endswith("_" + name + "_H_"), (path, guard)
        assert "#define " + guard + "\n" in text and "#endif  // " + guard in text, path


def run_setup(tmp_path, os_release, *args):
    release = tmp_path / "os-release"
    release.write_text(os_release)
    env = dict(ENV, PRUNING_OS_RELEASE_FILE=str(release))
    return subprocess.run([SETUP, *args], cwd=str(tmp_path), env=env, capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize("release", ['ID=ubuntu\nVERSION_ID="20.04"\n',
                                     'ID=debian\nVERSION_ID="11"\n'])
def test_setup_refuses_other_systems_with_a_clear_message(tmp_path, release):
    result = run_setup(tmp_path, release, "--no-build")
    assert result.returncode != 0
    assert "needs Debian 12" in result.stderr


def test_setup_is_idempotent_and_works_from_any_directory(tmp_path):
    result = run_setup(tmp_path, 'ID=debian\nVERSION_ID="12"\n', "--no-build")
    assert result.returncode == 0, result.stderr
    assert "Debian packages are installed" in result.stdout


def test_setup_rejects_unknown_arguments(tmp_path):
    result = run_setup(tmp_path, 'ID=debian\nVERSION_ID="12"\n', "--frobnicate")
    assert result.returncode != 0
    assert "unknown argument '--frobnicate'" in result.stderr


def test_a_second_build_waits_for_the_first(tmp_path):
    """Two campaigns started together (two master ports) each run the setup: while one builds
    (holds the workspace's build lock) the other waits, then builds; two catkin_make runs in one
    build folder at once broke each other's build. The build is a stand-in that logs its run."""
    builds = tmp_path / "builds.log"
    catkin_make = tmp_path / "catkin_make"
    catkin_make.write_text("#!/bin/sh\necho built >> '%s'\n" % builds)
    catkin_make.chmod(0o755)
    release = tmp_path / "os-release"
    release.write_text('ID=debian\nVERSION_ID="12"\n')
    env = dict(ENV, PRUNING_OS_RELEASE_FILE=str(release), PRUNING_CATKIN_MAKE=str(catkin_make))
    with open(os.path.join(WORKSPACE, ".catkin_ws_setup.lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # the first campaign's build
        setup = subprocess.Popen([SETUP], cwd=str(tmp_path), env=env, stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True)
        lines = []
        for line in setup.stdout:
            lines.append(line)
            if "waiting for another build" in line:
                break
        assert lines and "waiting for another build" in lines[-1], "".join(lines)
        assert setup.poll() is None and not builds.exists(), "built while the other built"
    output, _ = setup.communicate(timeout=60)
    assert setup.returncode == 0, "".join(lines) + output
    assert builds.read_text() == "built\n"


@pytest.mark.skipif(os.geteuid() != 0,
                    reason="needs root to run the script as an unprivileged user")
def test_setup_without_root_names_the_missing_packages():
    # pytest's tmp_path sits under a root-only folder: make one the unprivileged user can read.
    with tempfile.TemporaryDirectory(dir="/tmp") as directory:
        os.chmod(directory, 0o755)
        check_unprivileged_setup(pathlib.Path(directory))


def run_unprivileged_setup(tmp_path, *args):
    """The setup as user nobody, with one package that is surely not installed in the stack's
    list and another in the Slurm list."""
    packages = tmp_path / "packages.txt"
    packages.write_text("# one package that is surely not installed\n"
                        "pruning-stack-nonexistent-package\n")
    slurm_packages = tmp_path / "slurm_packages.txt"
    slurm_packages.write_text("pruning-slurm-nonexistent-package\n")
    release = tmp_path / "os-release"
    release.write_text('ID=debian\nVERSION_ID="12"\n')
    env = dict(ENV, PRUNING_OS_RELEASE_FILE=str(release), PRUNING_DEBIAN_PACKAGES=str(packages),
               PRUNING_SLURM_PACKAGES=str(slurm_packages))
    return subprocess.run(["setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups",
                           SETUP, "--no-build", *args], cwd=str(tmp_path), env=env,
                          capture_output=True, text=True, timeout=60)


def check_unprivileged_setup(tmp_path):
    result = run_unprivileged_setup(tmp_path)
    assert result.returncode != 0
    assert "pruning-stack-nonexistent-package" in result.stderr
    assert "run as root or with sudo" in result.stderr
    assert "pruning-slurm" not in result.stderr, "Slurm is installed only when asked"
    result = run_unprivileged_setup(tmp_path, "--with-slurm")
    assert result.returncode != 0
    assert "pruning-stack-nonexistent-package" in result.stderr
    assert "pruning-slurm-nonexistent-package" in result.stderr


# roslaunch resolves $(find) through the sourced workspace.
needs_sourced_workspace = pytest.mark.skipif(not os.environ.get("ROS_PACKAGE_PATH"),
                                             reason="source devel/setup.bash first "
                                                    "(run_tests.sh does)")

LAUNCH_FILES = sorted(glob.glob(os.path.join(WORKSPACE, "launch", "*.launch"))
                      + glob.glob(os.path.join(WORKSPACE, "src", "*", "launch", "*.launch")))
REQUIRED_ARGS = {"campaign.launch": ["run_dir:=/tmp/x"],
                 "trial_manager.launch": ["run_dir:=/tmp/x"]}


@needs_sourced_workspace
@pytest.mark.parametrize("launch", LAUNCH_FILES, ids=os.path.basename)
def test_every_shipped_launch_file_resolves(launch):
    """roslaunch parses the file, resolves every include, arg and $(find) and lists its nodes."""
    args = REQUIRED_ARGS.get(os.path.basename(launch), [])
    result = subprocess.run(["roslaunch", "--nodes", launch] + args, env=ENV, capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.strip(), "no node in %s" % launch


SERVO_CONFIG_DIR = os.path.join(WORKSPACE, "src", "pruning_visp_servo", "config")
SERVO_PROFILES = sorted(glob.glob(os.path.join(SERVO_CONFIG_DIR, "profiles", "*.yaml")))


def _flat_keys(tree, prefix=""):
    flat = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            flat.update(_flat_keys(value, prefix + key + "/"))
        else:
            flat[prefix + key] = value
    return flat


def _campaign_params(node, *args):
    """The parameters of node (e.g. "visp_servo") as the campaign launch file sets them."""
    result = subprocess.run(["roslaunch", "--dump-params",
                             os.path.join(WORKSPACE, "launch", "campaign.launch"),
                             "run_dir:=/tmp/x"] + list(args),
                            env=ENV, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    dumped = yaml.safe_load(result.stdout)
    prefix = "/%s/" % node
    return {key[len(prefix):]: value for key, value in dumped.items() if key.startswith(prefix)}


def _servo_params_of_campaign(*args):
    return _campaign_params("visp_servo", *args)


@needs_sourced_workspace
def test_full_previews_keep_every_frame_at_full_size_and_change_nothing_else():
    """full_previews:=true records what replay_tracker needs (every frame, full size); the rest
    of the trial manager's parameters stay trial_manager.yaml's."""
    plain = _campaign_params("trial_manager")
    full = _campaign_params("trial_manager", "full_previews:=true")
    assert (plain["preview_every"], plain["preview_scale"]) == (3, 0.5)
    assert (full["preview_every"], full["preview_scale"], full["jpeg_quality"]) == (1, 1.0, 98)
    assert ({k: v for k, v in full.items() if not k.startswith(("preview_", "jpeg_"))}
            == {k: v for k, v in plain.items() if not k.startswith(("preview_", "jpeg_"))})


def test_the_paper_reproduction_profile_is_shipped():
    assert os.path.join(SERVO_CONFIG_DIR, "profiles", "paper_reproduction.yaml") in SERVO_PROFILES


def _check_overlay(config_path, overlay_path, node, arg):
    """An overlay (servo profile, simulator scenario) changes only keys of its node's config,
    and `arg:=name` on the campaign puts its values on the node while every other parameter
    stays the config's. Returns the overlay's keys and the overlay's name."""
    with open(config_path) as f:
        config = _flat_keys(yaml.safe_load(f))
    with open(overlay_path) as f:
        overrides = _flat_keys(yaml.safe_load(f))
    assert overrides, "empty overlay"
    assert set(overrides) <= set(config), sorted(set(overrides) - set(config))
    name = os.path.splitext(os.path.basename(overlay_path))[0]
    loaded = _campaign_params(node, "%s:=%s" % (arg, name))
    plain = _campaign_params(node)
    for key, value in overrides.items():
        assert loaded[key] == value, key
    changed = {key for key in overrides if overrides[key] != config[key]}
    assert changed, "the overlay changes nothing"
    for key in changed:
        assert plain[key] == config[key], key
    assert ({key: value for key, value in loaded.items() if key not in overrides}
            == {key: value for key, value in plain.items() if key not in overrides})
    return overrides, name


@needs_sourced_workspace
@pytest.mark.parametrize("profile", SERVO_PROFILES, ids=os.path.basename)
def test_a_servo_profile_changes_only_known_keys_and_the_campaign_loads_it(profile):
    """Every key of a profile is one of visp_servo.yaml (the node rejects others), and
    servo_profile:= puts its values on the servo while the others stay the config's."""
    overrides, name = _check_overlay(os.path.join(SERVO_CONFIG_DIR, "visp_servo.yaml"), profile,
                                     "visp_servo", "servo_profile")
    # An explicit launch arg still wins over the profile.
    if "align_before_approach" in overrides:
        explicit = not overrides["align_before_approach"]
        forced = _servo_params_of_campaign("servo_profile:=" + name,
                                           "align_before_approach:=%s" % str(explicit).lower())
        assert forced["align_before_approach"] == explicit


TRACKER_CONFIG_DIR = os.path.join(WORKSPACE, "src", "cotracker_ros", "config")
TRACKER_PROFILES = sorted(glob.glob(os.path.join(TRACKER_CONFIG_DIR, "profiles", "*.yaml")))
SIM_CONFIG_DIR = os.path.join(WORKSPACE, "src", "pruning_sim", "config")
SIM_SCENARIOS = sorted(glob.glob(os.path.join(SIM_CONFIG_DIR, "scenarios", "*.yaml")))
# (the node's config, an overlay of it, the node, the campaign arg that loads the overlay)
OVERLAYS = ([(os.path.join(TRACKER_CONFIG_DIR, "tracker.yaml"), path, "tracker_node",
              "tracker_profile") for path in TRACKER_PROFILES]
            + [(os.path.join(SIM_CONFIG_DIR, "pruning_sim.yaml"), path, "pruning_sim",
                "scenario") for path in SIM_SCENARIOS])


def test_the_support_depth_tracker_profile_is_shipped():
    assert os.path.join(TRACKER_CONFIG_DIR, "profiles", "support_depth.yaml") in TRACKER_PROFILES


def test_the_wind_scenarios_are_shipped():
    names = [os.path.splitext(os.path.basename(path))[0] for path in SIM_SCENARIOS]
    assert {"wind_1cm_05hz", "wind_1cm_1hz", "wind_2cm_05hz"} <= set(names), names


@needs_sourced_workspace
@pytest.mark.parametrize("config, overlay, node, arg", OVERLAYS,
                         ids=[os.path.basename(o[1]) for o in OVERLAYS])
def test_an_overlay_changes_only_known_keys_and_the_campaign_loads_it(
        config, overlay, node, arg):
    """Every key of a tracker profile (a simulator scenario) is one of tracker.yaml
    (pruning_sim.yaml; the node rejects others), and tracker_profile:= (scenario:=) puts its
    values on the node while the others stay the config's."""
    _check_overlay(config, overlay, node, arg)


@needs_sourced_workspace
def test_real_robot_launch_leaves_the_drivers_description_and_state_publisher_alone():
    """Beside ur_robot_driver's bring-up: no second /robot_state_publisher, no overwritten
    /robot_description (it holds the robot's factory calibration); the tool-side frames come
    from a description rooted at tool0, the servo's IK chain from a copy of its own."""
    launch = os.path.join(WORKSPACE, "launch", "real_robot.launch")
    nodes = subprocess.run(["roslaunch", "--nodes", launch], env=ENV, capture_output=True,
                           text=True, timeout=60)
    assert nodes.returncode == 0, nodes.stdout + nodes.stderr
    assert "/robot_state_publisher" not in nodes.stdout.split()
    params = subprocess.run(["roslaunch", "--dump-params", launch], env=ENV, capture_output=True,
                            text=True, timeout=60)
    assert params.returncode == 0, params.stdout + params.stderr
    dumped = yaml.safe_load(params.stdout)
    assert "/robot_description" not in dumped
    tool = dumped["/pruning/tool_description"]
    assert "camera_color_optical_frame" in tool and "pruner_tcp" in tool
    assert "shoulder_pan_joint" not in tool
    assert "shoulder_pan_joint" in dumped["/pruning/robot_description"]
