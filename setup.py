"""ament_python package for crossmodal_ros. Python dependencies live in requirements.txt."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "crossmodal_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        (f"share/{PACKAGE}/config/train", glob("config/train/*.yaml")),
        (f"share/{PACKAGE}/models", glob("models/*")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="crossmodal_ros developers",
    maintainer_email="crossmodal-ros@example.org",
    description="Shared cross-modal trajectory prediction node (LiDAR top-down branch with RGB failover).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "crossmodal_predictor = crossmodal_ros.ros.node:main",
            "crossmodal-replay = crossmodal_ros.ros.replay:main",
            "crossmodal-demo = crossmodal_ros.ros.demo:main",
            "crossmodal-predict-bag = crossmodal_ros.tools.predict_bag:main",
            "crossmodal-sim = crossmodal_ros.tools.sim:main",
            "crossmodal-dataset = crossmodal_ros.tools.dataset:main",
            "crossmodal-train = crossmodal_ros.tools.train:main",
            "crossmodal-eval = crossmodal_ros.tools.evaluate:main",
            "crossmodal-compare = crossmodal_ros.tools.compare:main",
            "crossmodal-ablations = crossmodal_ros.tools.ablations:main",
            "crossmodal-bench = crossmodal_ros.tools.bench:main",
            "crossmodal-import = crossmodal_ros.tools.import_data:main",
            "crossmodal-soak = crossmodal_ros.ros.soak:main",
        ],
    },
)
