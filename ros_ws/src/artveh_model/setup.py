from setuptools import find_packages, setup

package_name = 'artveh_model'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/artveh_model']),
        ('share/artveh_model', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='artveh developers',
    maintainer_email='dev@artveh.invalid',
    description='ROS-free library for the articulated vehicle: parameters, kinematics, shared geometry, '
                'slip profiles, error dynamics, PER/RMSE, Bezier curves, footprints, the scenario schema '
                'and the diagnostics codec.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'model_demo = artveh_model.demo:main',
        ],
    },
)
