from setuptools import find_packages, setup

package_name = 'artveh_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_ros']),
        ('share/artveh_ros', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description='The thin ROS 2 layer shared by every artveh node wrapper.',
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
