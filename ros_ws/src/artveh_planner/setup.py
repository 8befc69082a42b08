from setuptools import find_packages, setup

package_name = 'artveh_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_planner']),
        ('share/artveh_planner', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description='Bug-like online planner with Bezier smoothing and the coordinate converter '
                '(path to displacement, heading and curvature errors).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'planner = artveh_planner.planner_node:main',
            'converter = artveh_planner.converter_node:main',
        ],
    },
)
