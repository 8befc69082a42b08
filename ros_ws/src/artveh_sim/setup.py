import glob

from setuptools import find_packages, setup

package_name = 'artveh_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_sim']),
        ('share/artveh_sim', ['package.xml']),
        ('share/artveh_sim/scenarios', sorted(glob.glob('scenarios/*.yaml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description='Plant simulator, range-sensor emulator and MCAP recorder nodes for the articulated vehicle, '
                'the bag layer and the run analysis, with the shipped scenarios.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant = artveh_sim.plant_node:main',
            'range_sensor = artveh_sim.range_sensor_node:main',
            'recorder = artveh_sim.recorder_node:main',
        ],
    },
)
