from setuptools import find_packages, setup

package_name = 'artveh_estimation'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_estimation']),
        ('share/artveh_estimation', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description=('Slip estimation: an extended Kalman filter on the slip kinematics (thesis eq 2.18) fusing pose, '
                 'articulation, speed and yaw-rate sensors into pose, speed, articulation and front/rear slip '
                 'estimates with covariances.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'estimator = artveh_estimation.estimator_node:main',
        ],
    },
)
