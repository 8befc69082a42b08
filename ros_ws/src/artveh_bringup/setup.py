from glob import glob

from setuptools import find_packages, setup

package_name = 'artveh_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_bringup']),
        ('share/artveh_bringup', ['package.xml']),
        ('share/artveh_bringup/sweeps', glob('sweeps/*.yaml')),
        ('share/artveh_bringup/params', glob('params/*.yaml')),
        ('share/artveh_bringup/foxglove', glob('foxglove/*.json')),
        ('share/artveh_bringup/dds', glob('dds/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description='What a launch package does, for the artveh graph: the nodes of a scenario, their processes, '
                'the readiness monitor, the outcome and summary of a run; the thesis reproduction and its report.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'run_scenario = artveh_bringup.run_cli:main',
            'reproduce_thesis = artveh_bringup.reproduce_cli:main',
            'sweep = artveh_bringup.sweep:main',
            'viz_bridge = artveh_bringup.viz_bridge:main',
            'container = artveh_bringup.container:main',
        ],
    },
)
